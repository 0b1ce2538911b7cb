cmake_minimum_required(VERSION 3.18)
project(infilljoint VERSION 1.0.0 LANGUAGES C CXX)

# Layout: cpp/include (header-only core + C ABI header), cpp/src (C ABI
# library), python/src (pybind11 module), tests/cpp and tests/c (ctest),
# bench (benchmarks), examples (hosts).
option(INFILLJOINT_BUILD_TESTS "Build the C and C++ tests (ctest)" ${PROJECT_IS_TOP_LEVEL})
option(INFILLJOINT_BUILD_PYTHON "Build the pybind11 module (on in the wheel)" OFF)
option(INFILLJOINT_BUILD_BENCH "Build the benchmarks in bench/" OFF)
option(INFILLJOINT_BUILD_EXAMPLES "Build the example hosts in examples/" ${PROJECT_IS_TOP_LEVEL})
option(INFILLJOINT_NATIVE "Compile the library and module for this machine's CPU only (-march=native); off: portable binaries whose batch kernels pick SSE2/AVX2/AVX-512 at run time" OFF)

# Warnings of every C and C++ target defined below (library, module, tests,
# examples, benchmarks); -Werror with INFILLJOINT_WERROR (tools/test.sh turns
# it on under CI=true). Imported targets (Eigen, pybind11) are system headers.
option(INFILLJOINT_WERROR "Treat compiler warnings as errors (on in CI)" OFF)
if(CMAKE_CXX_COMPILER_ID MATCHES "GNU|Clang")
  add_compile_options(-Wall -Wextra $<$<BOOL:${INFILLJOINT_WERROR}>:-Werror>)
endif()

if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

# Eigen: the system's first (Debian's libeigen3-dev, Homebrew, a cluster's
# module), else the copy pip installs as a build requirement (PyPI's
# cmeel-eigen, under site-packages/cmeel.prefix), so `pip install .` needs no
# system package. To build against cmeel's with a system Eigen present, hide
# the system one: -DCMAKE_IGNORE_PREFIX_PATH=/usr (tools/wheel.sh does).
find_package(Eigen3 3.3 QUIET NO_MODULE)
if(NOT Eigen3_FOUND)
  if(NOT Python_EXECUTABLE)
    find_package(Python 3.9 QUIET COMPONENTS Interpreter)
  endif()
  if(Python_EXECUTABLE)
    execute_process(COMMAND ${Python_EXECUTABLE} -m cmeel cmake
      OUTPUT_VARIABLE IJ_CMEEL_PREFIX OUTPUT_STRIP_TRAILING_WHITESPACE ERROR_QUIET)
  endif()
  find_package(Eigen3 3.3 NO_MODULE HINTS ${IJ_CMEEL_PREFIX})
  if(NOT Eigen3_FOUND)
    message(FATAL_ERROR "infilljoint needs Eigen >= 3.3: install Debian's libeigen3-dev, or "
      "`pip install cmeel-eigen` into the Python that builds (pip install . does), or set Eigen3_DIR")
  endif()
endif()
message(STATUS "infilljoint: Eigen ${Eigen3_VERSION} from ${Eigen3_DIR}")
include(GNUInstallDirs)
include(CMakePackageConfigHelpers)

if(SKBUILD)
  # Inside the wheel everything lives under site-packages/infilljoint.
  set(IJ_INCLUDE_DIR include)
  set(IJ_LIB_DIR lib)
else()
  set(IJ_INCLUDE_DIR ${CMAKE_INSTALL_INCLUDEDIR})
  set(IJ_LIB_DIR ${CMAKE_INSTALL_LIBDIR})
endif()
set(IJ_CMAKE_DIR ${IJ_LIB_DIR}/cmake/infilljoint)

# Flags of the compiled targets: the explicit batch kernel vectorizes only
# without errno-setting math and with if-converted selects; neither flag
# changes IEEE results or NaN propagation (no -ffast-math). FMA contraction
# is off so that results do not depend on the CPU (the batch kernels are
# built for several instruction sets: cpp/cmake/batch_kernels.cmake).
# -march=native is opt-in (INFILLJOINT_NATIVE).
function(infilljoint_optimize target)
  if(CMAKE_CXX_COMPILER_ID MATCHES "GNU|Clang")
    target_compile_options(${target} PRIVATE -fno-math-errno -fno-trapping-math -fopenmp-simd -ffp-contract=off)
    target_compile_definitions(${target} PRIVATE INFILLJOINT_OPENMP_SIMD)
    if(INFILLJOINT_NATIVE)
      target_compile_options(${target} PRIVATE -march=native)
    endif()
  endif()
endfunction()

# The version header, from project(VERSION) above (the one source).
set(IJ_GENERATED_INCLUDE ${CMAKE_CURRENT_BINARY_DIR}/generated)
configure_file(cpp/cmake/version.h.in ${IJ_GENERATED_INCLUDE}/infilljoint/version.h @ONLY)

# Header-only core.
add_library(infilljoint INTERFACE)
add_library(infilljoint::infilljoint ALIAS infilljoint)
target_include_directories(infilljoint INTERFACE
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/cpp/include>
  $<BUILD_INTERFACE:${IJ_GENERATED_INCLUDE}>
  $<INSTALL_INTERFACE:${IJ_INCLUDE_DIR}>)
target_compile_features(infilljoint INTERFACE cxx_std_17)
target_link_libraries(infilljoint INTERFACE Eigen3::Eigen)

# The batch kernels, one build per instruction set, and their dispatch.
include(cpp/cmake/batch_kernels.cmake)

# The C ABI: a thin shared library over the same headers.
add_library(infilljoint_c SHARED cpp/src/c_api.cpp)
infilljoint_link_batch_kernels(infilljoint_c)
add_library(infilljoint::c_api ALIAS infilljoint_c)
target_link_libraries(infilljoint_c PRIVATE infilljoint)
infilljoint_optimize(infilljoint_c)
target_include_directories(infilljoint_c PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/cpp/include>
  $<BUILD_INTERFACE:${IJ_GENERATED_INCLUDE}>
  $<INSTALL_INTERFACE:${IJ_INCLUDE_DIR}>)
set_target_properties(infilljoint_c PROPERTIES
  CXX_VISIBILITY_PRESET hidden VISIBILITY_INLINES_HIDDEN ON
  VERSION ${PROJECT_VERSION} SOVERSION ${PROJECT_VERSION_MAJOR}
  EXPORT_NAME c_api)

install(DIRECTORY cpp/include/ DESTINATION ${IJ_INCLUDE_DIR})
install(FILES ${IJ_GENERATED_INCLUDE}/infilljoint/version.h DESTINATION ${IJ_INCLUDE_DIR}/infilljoint)
install(TARGETS infilljoint infilljoint_c EXPORT infilljointTargets
  LIBRARY DESTINATION ${IJ_LIB_DIR} ARCHIVE DESTINATION ${IJ_LIB_DIR}
  RUNTIME DESTINATION ${IJ_LIB_DIR} INCLUDES DESTINATION ${IJ_INCLUDE_DIR})
install(EXPORT infilljointTargets NAMESPACE infilljoint:: DESTINATION ${IJ_CMAKE_DIR})
configure_package_config_file(cpp/cmake/infilljointConfig.cmake.in
  ${CMAKE_CURRENT_BINARY_DIR}/infilljointConfig.cmake INSTALL_DESTINATION ${IJ_CMAKE_DIR})
write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/infilljointConfigVersion.cmake
  COMPATIBILITY SameMinorVersion)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/infilljointConfig.cmake
  ${CMAKE_CURRENT_BINARY_DIR}/infilljointConfigVersion.cmake DESTINATION ${IJ_CMAKE_DIR})

if(INFILLJOINT_BUILD_PYTHON)
  find_package(Python 3.9 REQUIRED COMPONENTS Interpreter Development.Module)
  find_package(pybind11 CONFIG REQUIRED)
  # one binding file per concept (python/src/bindings.hpp lists them)
  pybind11_add_module(_core python/src/bindings.cpp python/src/parameters.cpp python/src/relation.cpp
    python/src/joint.cpp python/src/joint3d.cpp python/src/paths.cpp python/src/batch.cpp
    python/src/parameter_table.cpp)
  target_link_libraries(_core PRIVATE infilljoint)
  infilljoint_link_batch_kernels(_core)
  infilljoint_optimize(_core)
  install(TARGETS _core LIBRARY DESTINATION .)
endif()

if(INFILLJOINT_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
# The 3DEC/UDEC joint-model plugin: against Itasca's SDK, or the stand-in for the tests.
if(INFILLJOINT_BUILD_TESTS OR ITASCA_JMODEL_SDK)
  add_subdirectory(plugins/itasca)
endif()
if(INFILLJOINT_BUILD_BENCH AND EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/bench/CMakeLists.txt)
  add_subdirectory(bench)
endif()
if(INFILLJOINT_BUILD_EXAMPLES AND EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/examples/CMakeLists.txt)
  add_subdirectory(examples)
endif()
