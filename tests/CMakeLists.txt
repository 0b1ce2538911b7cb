# C and C++ tests, run by ctest.
add_executable(test_core cpp/test_core.cpp)
target_link_libraries(test_core PRIVATE infilljoint)
add_test(NAME core COMMAND test_core)

add_executable(test_extensions cpp/test_extensions.cpp)
target_link_libraries(test_extensions PRIVATE infilljoint)
add_test(NAME extensions COMMAND test_extensions)

add_executable(test_c_abi c/test_c_abi.c)
target_link_libraries(test_c_abi PRIVATE infilljoint_c)
if(UNIX)
  target_link_libraries(test_c_abi PRIVATE m)  # the C test uses <math.h>
endif()
set_target_properties(test_c_abi PROPERTIES C_STANDARD 99)
add_test(NAME c_abi COMMAND test_c_abi)

# Runtime CPU dispatch: every kernel build gives the plain core's bits; the
# environment variable INFILLJOINT_ISA picks the build.
add_executable(test_dispatch cpp/test_dispatch.cpp)
target_link_libraries(test_dispatch PRIVATE infilljoint)
infilljoint_link_batch_kernels(test_dispatch)
add_test(NAME dispatch COMMAND test_dispatch)
foreach(isa ${INFILLJOINT_BATCH_ISAS} bogus)
  add_test(NAME dispatch_env_${isa} COMMAND test_dispatch isa ${isa})
  set_tests_properties(dispatch_env_${isa} PROPERTIES ENVIRONMENT INFILLJOINT_ISA=${isa})
endforeach()

# Stability stress tests (tests/cpp/test_stress.cpp): the short version runs
# in ctest; the long one (10^6 increments per path, ~15 s) with
# -DINFILLJOINT_LONG_TESTS=ON and `ctest -L long`, or `test_stress long`.
option(INFILLJOINT_LONG_TESTS "Register the long stress tests (ctest -L long)" OFF)
add_executable(test_stress cpp/test_stress.cpp)
target_link_libraries(test_stress PRIVATE infilljoint)
add_test(NAME stress COMMAND test_stress)
if(INFILLJOINT_LONG_TESTS)
  add_test(NAME stress_long COMMAND test_stress long)
  set_tests_properties(stress_long PROPERTIES LABELS long TIMEOUT 600)
endif()

# The consistent tangent against finite differences (tests/cpp/test_tangent.cpp).
add_executable(test_tangent cpp/test_tangent.cpp)
target_link_libraries(test_tangent PRIVATE infilljoint)
add_test(NAME tangent COMMAND test_tangent)
add_executable(test_tangent_extended cpp/test_tangent_extended.cpp)
target_link_libraries(test_tangent_extended PRIVATE infilljoint)
add_test(NAME tangent_extended COMMAND test_tangent_extended)
add_executable(test_c_tangent c/test_c_tangent.c)
target_link_libraries(test_c_tangent PRIVATE infilljoint_c)
if(UNIX)
  target_link_libraries(test_c_tangent PRIVATE m)
endif()
set_target_properties(test_c_tangent PROPERTIES C_STANDARD 99)
add_test(NAME c_tangent COMMAND test_c_tangent)

# The explicit fast path, 2D and 3D (tests/cpp/test_explicit.cpp).
add_executable(test_explicit cpp/test_explicit.cpp)
target_link_libraries(test_explicit PRIVATE infilljoint)
add_test(NAME explicit COMMAND test_explicit)

# The 3D step on a curved path against an unsplit RK4 reference (tests/cpp/test_joint3d.cpp).
add_executable(test_joint3d cpp/test_joint3d.cpp)
target_link_libraries(test_joint3d PRIVATE infilljoint)
add_test(NAME joint3d COMMAND test_joint3d)

# Hostile input through the C ABI (tests/cpp/test_hostile.cpp): the
# reproducers of the audit and a short soak; the 10^7-step soak with
# -DINFILLJOINT_LONG_TESTS=ON and `ctest -L long`, or `test_hostile soak 10000000`.
add_executable(test_hostile cpp/test_hostile.cpp)
find_package(Threads REQUIRED)  # the long soak over threads (test_hostile soak N T)
target_link_libraries(test_hostile PRIVATE infilljoint infilljoint_c Threads::Threads)
add_test(NAME hostile COMMAND test_hostile)
if(INFILLJOINT_LONG_TESTS)
  add_test(NAME hostile_soak_long COMMAND test_hostile soak 10000000)
  set_tests_properties(hostile_soak_long PROPERTIES LABELS long TIMEOUT 7200)
endif()
