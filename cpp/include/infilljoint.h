/* infilljoint C ABI: the relation for infilled rock joints of Duriez, Darve
 * & Donze, for block codes and any other host. Link against the shared
 * library `infilljoint_c` (CMake: infilljoint::c_api).
 *
 * Units: any consistent system; the defaults are the paper's MPa and mm
 * (moduli in MPa/mm). Hosts in SI set the parameters in Pa and m (see
 * ij_model_scale). Signs: sigma > 0 in compression, u > 0 in closure.
 *
 * Every function returning int returns 0 on success or a negative IJ_E_*
 * code; on failure nothing it was given is changed. The steps may also
 * return IJ_W_TOLERANCE (= 1, the one positive code): done, but the
 * tolerance could not be met within the step's work bound; the state was
 * advanced and is within the domain, D (tangents) is finite. Hosts that
 * test `< 0` for a failure need no change. Functions never print.
 *
 * Work bound (docs/stability.md): every step call does at most about 160
 * evaluations of the explicit fast path plus IJ_STEP_EVALUATIONS
 * (ij_step3d_cns: IJ_CNS_EVALUATIONS; any step of a model with an extension
 * on: IJ_EXTENDED_EVALUATIONS) evaluations of the moduli in the integrator
 * (and one last Runge-Kutta step), whatever the parameters, state,
 * increment and tolerance: a few milliseconds at most on a current core.
 * Tolerances below 1e-14 are refused (IJ_E_TOLERANCE).
 * Threads: an ij_model is read-only during steps, so one model may serve
 * any number of threads stepping distinct states. */
#ifndef INFILLJOINT_H
#define INFILLJOINT_H

#include <stddef.h>
#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

#if defined(IJ_STATIC)
#  define IJ_API /* linked in statically (the 3DEC plugin): nothing exported */
#elif defined(_WIN32)
#  ifdef IJ_BUILDING
#    define IJ_API __declspec(dllexport)
#  else
#    define IJ_API __declspec(dllimport)
#  endif
#else
#  define IJ_API __attribute__((visibility("default")))
#endif

/* The work bound of one step's integrator, in evaluations of the moduli
 * (infilljoint::host_step_evaluations; docs/stability.md). */
#define IJ_STEP_EVALUATIONS 15000
/* The same for a CNS step (ij_step3d_cns), which solves du at each stage. */
#define IJ_CNS_EVALUATIONS 8000
/* The same for any step of a model with an extension on (each evaluation of
 * its law costs several transcendentals). */
#define IJ_EXTENDED_EVALUATIONS 6000

/* Version of this header (IJ_VERSION_MAJOR, _MINOR, _PATCH, _STRING), from
 * the build's project(VERSION). ABI promise (docs/block-code.md, "ABI and versions"): within one
 * IJ_VERSION_MAJOR, functions are only added, struct layouts and status codes
 * never change; a layout change comes with a new major version. */
#include "infilljoint/version.h"
/* The status codes: IJ_OK = 0, every failure negative, IJ_W_TOLERANCE = 1
 * (the list, with the messages, in infilljoint/status_list.h). */
#include "infilljoint/status_list.h"

enum {
#define IJ_STATUS_ENUM(c_name, cpp_name, value, message) c_name = value,
  IJ_STATUS_LIST(IJ_STATUS_ENUM)
#undef IJ_STATUS_ENUM
};

/* State flags (ij_state.flags), set by each successful step. */
enum { IJ_FLAG_SLIDING = 1, IJ_FLAG_OPEN = 2 };

typedef struct ij_model ij_model;

/* One joint / contact. Hosts read tau, sigma, u, gamma and keep the rest. */
typedef struct ij_state {
  double tau;      /* shear stress */
  double sigma;    /* normal stress, > 0 in compression */
  double u;        /* normal relative displacement, > 0 in closure */
  double gamma;    /* shear relative displacement */
  double opening;  /* internal: extension past sigma = 0 (> 0: open) */
  double slide;    /* accumulated forward sliding on the Mohr-Coulomb line (mm
                      with the defaults): advanced by models with an extension
                      on, read by the line-dilatancy extension; 0 from
                      ij_state_init, unchanged under the paper's relation. */
  uint32_t flags;  /* IJ_FLAG_* */
  uint32_t reserved;
} ij_state;

/* ---- models: the parameter set ------------------------------------------ */

/* A new model holding Table 2's parameters (MPa, mm, degrees) and the
 * extensions off. Returns: the model, or NULL if out of memory. Free it with
 * ij_model_destroy. */
IJ_API ij_model *ij_model_create(void);
/* Frees a model from ij_model_create; NULL is ignored. No step may run on it
 * meanwhile. */
IJ_API void ij_model_destroy(ij_model *model);
/* Sets one parameter by its Python name (N_gamma0, ..., phi_deg, phi_c_deg,
 * ...; ij_parameter_name lists them), in the model's units (MPa, mm,
 * degrees unless rescaled by ij_model_scale). Returns: IJ_OK;
 * IJ_E_NULL (model or name NULL); IJ_E_UNKNOWN_PARAMETER; IJ_E_PARAMETER
 * (a value outside its range, NaN or infinite, or one that makes the set
 * invalid, e.g. phi_c_deg >= phi_deg). On failure: the model is unchanged.
 * Not concurrently with steps on the same model. */
IJ_API int ij_model_set(ij_model *model, const char *name, double value);
/* Reads one parameter by name into *value (the model's units). Returns:
 * IJ_OK; IJ_E_NULL (model, name or value NULL); IJ_E_UNKNOWN_PARAMETER.
 * On failure: *value is unchanged. */
IJ_API int ij_model_get(const ij_model *model, const char *name, double *value);
/* Rescales every dimensional parameter: stresses (and moduli per length's
 * stress part) x stress_factor, lengths x length_factor; 1e6, 1e-3 turns
 * MPa, mm into Pa, m. Angles and ratios are kept. Returns: IJ_OK;
 * IJ_E_NULL; IJ_E_PARAMETER (a factor <= 0, NaN or infinite, or a scaled
 * value out of range). On failure: the model is unchanged. */
IJ_API int ij_model_scale(ij_model *model, double stress_factor, double length_factor);
/* The number of parameters (every name ij_model_set accepts). */
IJ_API size_t ij_parameter_count(void);
/* The i-th parameter name, 0 <= i < ij_parameter_count(); NULL past the end.
 * The string is static: do not free it. */
IJ_API const char *ij_parameter_name(size_t i);

/* ---- 2D joints: one shear component ------------------------------------- */

/* Sets *state to a closed joint at (tau, sigma) (stress units), u = gamma =
 * 0, no opening, no sliding; (0, 0) is the virgin state. Returns: IJ_OK;
 * IJ_E_NULL; IJ_E_STATE (sigma < 0 or |tau| > sigma tan(phi));
 * IJ_E_NONFINITE. On failure: *state is unchanged. */
IJ_API int ij_state_init(const ij_model *model, ij_state *state, double tau, double sigma);
/* One straight increment of the relative displacements (dgamma, du) (length
 * units; du > 0 closes), integrated with error control tol (relative, with
 * the absolute floor sigma_ref for stresses; 1e-8 is a good default), from
 * and into *state (tau, sigma in stress units; u, gamma advanced by du,
 * dgamma; flags set). Returns: IJ_OK; IJ_W_TOLERANCE (done within the
 * work bound but tol not met: *state advanced, in the domain, finite);
 * IJ_E_NULL; IJ_E_NONFINITE (an
 * increment, tol or state field NaN or infinite); IJ_E_TOLERANCE (tol
 * outside [1e-14, 1)); IJ_E_STATE (*state outside the domain: ij_state_project
 * brings it in); IJ_E_SUBSTEPS (the integrator's substep budget ran out).
 * On failure: *state is unchanged. */
IJ_API int ij_step(const ij_model *model, ij_state *state, double dgamma, double du, double tol);
/* n contacts at once, each as ij_step: states[i] takes the increment
 * (dgamma[i], du[i]) (arrays of n; length units). status (n ints, may be
 * NULL) receives each contact's code on every return (a call refused as a
 * whole, e.g. for its tolerance, writes that code into every entry).
 * Returns: IJ_OK if every contact succeeded (and for n = 0), else the first
 * failing contact's code, else IJ_W_TOLERANCE if a contact had it;
 * IJ_E_NULL (model NULL, or states, dgamma or du NULL with n > 0). On
 * failure: a failing contact keeps its state, the others are updated. Each
 * contact is exactly (bit for bit, code and flags included, zero increments
 * too) ij_step on it. */
IJ_API int ij_step_batch(const ij_model *model, size_t n, ij_state *states, const double *dgamma,
                         const double *du, double tol, int *status);
/* Eq. 13 evaluated once at (tau, sigma) for (dgamma, du): no substepping, no
 * projection onto the line (for checks). Writes *dtau, *dsigma (stress
 * units). Returns: IJ_OK; IJ_E_NULL (model, dtau or dsigma NULL);
 * IJ_E_NONFINITE; IJ_E_STATE. On failure: *dtau and *dsigma are unchanged. */
IJ_API int ij_increment(const ij_model *model, double tau, double sigma, double dgamma, double du,
                        double *dtau, double *dsigma);
/* The moduli P+ and P- of eq. 11 at (tau, sigma), each row-major
 * [G_gamma, G_u, N_gamma, N_u] (stress per length); with the reversal
 * extensions on (reversal_contraction, reversal_stiffness_ratio) P- is that
 * of a step back, which is what they change. Returns: IJ_OK;
 * IJ_E_NULL (model, plus or minus NULL); IJ_E_STATE; IJ_E_NONFINITE. On
 * failure: plus and minus are unchanged. */
IJ_API int ij_moduli(const ij_model *model, double tau, double sigma, double plus[4], double minus[4]);

/* The message of a status code (IJ_OK or an IJ_E_* value; another value
 * gets "unknown status code"). The string is static: do not free it. */
IJ_API const char *ij_status_message(int code);
/* IJ_VERSION_STRING of the library that is linked (compare it with the
 * header's to catch a stale library). Static string. */
IJ_API const char *ij_version(void);

/* ---- 3D joints (two shear components; see docs/block-code.md) ----------
 * The shear increment splits along and across the current shear stress: the
 * part along it follows the paper's relation, the part across it turns tau
 * at G_gamma0 without changing |tau|. For a fixed shear direction this is
 * exactly the 2D relation; it is isotropic in the joint plane and keeps
 * |tau| <= sigma tan(phi). */
typedef struct ij_state3d {
  double tau1, tau2;     /* shear stress components in the joint plane */
  double sigma;          /* normal stress, > 0 in compression */
  double u;              /* normal relative displacement, > 0 in closure */
  double gamma1, gamma2; /* shear relative displacement components */
  double opening;        /* internal: extension past sigma = 0 (> 0: open) */
  double slide;          /* as ij_state.slide */
  uint32_t flags;        /* IJ_FLAG_* */
  uint32_t reserved;
} ij_state3d;

/* Sets *state to a closed 3D joint at (tau1, tau2, sigma) (stress units), u
 * = gamma1 = gamma2 = 0. Returns: IJ_OK; IJ_E_NULL; IJ_E_STATE (sigma < 0
 * or |tau| > sigma tan(phi)); IJ_E_NONFINITE. On failure: *state is
 * unchanged. */
IJ_API int ij_state3d_init(const ij_model *model, ij_state3d *state, double tau1, double tau2, double sigma);
/* One straight 3D increment (dgamma1, dgamma2, du) (length units) with
 * error control tol, as ij_step. Returns: IJ_OK; IJ_E_NULL;
 * IJ_E_NONFINITE; IJ_E_TOLERANCE; IJ_E_STATE; IJ_E_SUBSTEPS. On failure:
 * *state is unchanged. */
IJ_API int ij_step3d(const ij_model *model, ij_state3d *state, double dgamma1, double dgamma2, double du,
                     double tol);
/* A shear increment (dgamma1, dgamma2) under a normal spring of stiffness K
 * >= 0 (stress per length): dsigma = -K du, du follows (K = 0: constant
 * normal load). Returns: IJ_OK; IJ_W_TOLERANCE; IJ_E_NULL; IJ_E_NONFINITE
 * (K included); IJ_E_LEG (K < 0: its message names the stiffness);
 * IJ_E_TOLERANCE; IJ_E_STATE; IJ_E_SUBSTEPS (the work bound ran out: a CNS
 * step is then refused); IJ_E_ROOT (no du meets the spring). On failure:
 * *state is unchanged. */
IJ_API int ij_step3d_cns(const ij_model *model, ij_state3d *state, double dgamma1, double dgamma2, double K,
                         double tol);
/* n 3D contacts at once, each exactly ij_step3d (arrays of n). Returns and
 * status as ij_step_batch. On failure: a failing contact keeps its state,
 * the others are updated. */
IJ_API int ij_step3d_batch(const ij_model *model, size_t n, ij_state3d *states, const double *dgamma1,
                           const double *dgamma2, const double *du, double tol, int *status);

/* The instruction set the batch calls run on: "sse2", "avx2" or "avx512"
 * (chosen at the first call from the CPU; the environment variable
 * INFILLJOINT_ISA=sse2|avx2|avx512 forces a lower one), "native" in a
 * -DINFILLJOINT_NATIVE=ON build, "portable" where there is no dispatch.
 * Results are bit-identical on all of them. */
IJ_API const char *ij_batch_isa(void);

/* ---- host states, ABI handshake --------------------------------------
 * Bringing a state a host built itself (rotated, rescaled or initialised
 * forces) into the relation's domain. Each bit of *done (may be NULL) says
 * what was changed; 0: the state was admissible and is unchanged. */
enum {
  IJ_PROJECT_LINE = 1,    /* |tau| > sigma tan(phi): tau scaled onto the line, direction kept */
  IJ_PROJECT_TENSION = 2, /* sigma < 0: the joint opened, tau = sigma = 0 */
  IJ_PROJECT_OPENING = 4  /* opening < 0, or > 0 under load: opening set to 0 */
};
/* Projects *state into the domain (bits above in *done). u, gamma, slide
 * and flags are kept. Returns: IJ_OK; IJ_E_NULL (model or state NULL);
 * IJ_E_NONFINITE (a NaN or infinite field, slide included); IJ_E_STATE
 * (slide < 0). On failure: *state and *done are unchanged. */
IJ_API int ij_state_project(const ij_model *model, ij_state *state, uint32_t *done);
/* The same for a 3D state (|tau| is the norm of (tau1, tau2)). Returns and
 * failure as ij_state_project. */
IJ_API int ij_state3d_project(const ij_model *model, ij_state3d *state, uint32_t *done);

/* The struct-size handshake: a host calls
 *   ij_abi_check(sizeof(ij_state), sizeof(ij_state3d))
 * once. Returns: IJ_OK when its header matches the library, else IJ_E_ABI.
 * Changes nothing. */
IJ_API int ij_abi_check(size_t state_size, size_t state3d_size);

/* ---- Consistent tangents for implicit hosts (docs/implicit.md) ----------
 * The same step as ij_step (the state left is bit-identical, the same
 * explicit or integrated path) plus D = d(tau, sigma)/d(dgamma, du) of the
 * finite increment, row-major [dtau/ddgamma, dtau/ddu, dsigma/ddgamma,
 * dsigma/ddu]: the exact derivative of the numerical increment map (its
 * steps, events and projections differentiated as taken; with the
 * extensions on, the accumulated sliding carried too). D = 0 for a joint open (or at
 * sigma = 0) at the end of the step; for a zero increment (P+ + P-)/2 at the
 * state, the mean over all directions. Returns: as ij_step, except
 * IJ_W_TOLERANCE where the step met tol but its tangent could not be carried
 * (not finite: an increment below ~1e-154, whose square underflows), and
 * IJ_E_NULL for D NULL. D is written on success and with IJ_W_TOLERANCE
 * (then, for a 3D step or a tangent that could not be carried, the mean
 * tangent at the end state); never NaN or infinite. On failure: *state and D
 * are unchanged. */
IJ_API int ij_step_tangent(const ij_model *model, ij_state *state, double dgamma, double du, double tol,
                           double D[4]);
/* n contacts, each as ij_step_tangent (zero increments: state kept, D as
 * above); D holds 4 n doubles, contact i at D[4 i .. 4 i + 3]. Returns and
 * status as ij_step_batch (IJ_E_NULL for D NULL with n > 0). On failure: a
 * failing contact keeps its state and D entries, the others are updated. */
IJ_API int ij_step_batch_tangent(const ij_model *model, size_t n, ij_state *states, const double *dgamma,
                                 const double *du, double tol, double *D, int *status);
/* The same over separate arrays (opening may be NULL: not kept); D holds
 * 4 n doubles by component: D[k n + i], k = 0..3 as above. The arrays carry
 * no accumulated sliding: IJ_E_UNSUPPORTED (every contact, states kept) for a
 * model with line_dilatancy > 0, which reads it; use ij_step_batch_tangent.
 * Returns and failure as ij_step_batch_tangent. */
IJ_API int ij_step_batch_tangent_soa(const ij_model *model, size_t n, double *tau, double *sigma, double *u,
                                     double *gamma, double *opening, const double *dgamma, const double *du,
                                     double tol, double *D, int *status);

/* The same step as ij_step3d plus D = d(tau1, tau2, sigma)/d(dgamma1,
 * dgamma2, du), row-major 3x3, through the along/across split as
 * implemented (docs/implicit.md). Zero when open at the end. The paper's
 * relation only. Returns: as ij_step3d (the state is ij_step3d's bit for
 * bit), except IJ_W_TOLERANCE with the mean tangent where the tangent could
 * not be carried (as ij_step_tangent; also a shear increment below ~1e-154
 * beside a larger normal one); IJ_E_NULL for D NULL; IJ_E_UNSUPPORTED with
 * any extension on. On failure: *state and D are unchanged. */
IJ_API int ij_step3d_tangent(const ij_model *model, ij_state3d *state, double dgamma1, double dgamma2, double du,
                             double tol, double D[9]);

#ifdef __cplusplus
}
#endif
#endif /* INFILLJOINT_H */
