# Benchmarks (not part of the test suite): python bench/run.py builds and runs
# them. Flags: -O3 -march=native, -fno-math-errno (so that sqrt vectorizes)
# and -fno-trapping-math (so that the selects are if-converted on AVX2;
# not -ffast-math: NaN checks stay), OpenMP for the simd loops and threads.
include(CheckCXXCompilerFlag)
find_package(OpenMP COMPONENTS CXX)
set(IJ_BENCH_FLAGS -O3 -fno-math-errno -fno-trapping-math)
check_cxx_compiler_flag(-march=native IJ_HAS_MARCH_NATIVE)
if(IJ_HAS_MARCH_NATIVE)
  list(APPEND IJ_BENCH_FLAGS -march=native)
endif()
# 512-bit vectors only where this CPU has AVX-512 (elsewhere the flag only
# misstates the build in docs/performance.md)
include(CheckCXXSourceCompiles)
check_cxx_compiler_flag(-mprefer-vector-width=512 IJ_HAS_VW512)
if(IJ_HAS_VW512 AND IJ_HAS_MARCH_NATIVE)
  set(CMAKE_REQUIRED_FLAGS -march=native)
  check_cxx_source_compiles([=[
#if !defined(__AVX512F__)
#error no AVX-512
#endif
int main() { return 0; }
]=] IJ_NATIVE_HAS_AVX512)
  unset(CMAKE_REQUIRED_FLAGS)
  if(IJ_NATIVE_HAS_AVX512)
    list(APPEND IJ_BENCH_FLAGS -mprefer-vector-width=512)
  endif()
endif()
foreach(b bench_batch bench_paths bench_extensions bench_worst bench_work)
  add_executable(${b} ${b}.cpp)
  target_link_libraries(${b} PRIVATE infilljoint)
  if(b STREQUAL bench_batch AND NOT INFILLJOINT_NATIVE)
    # the portable library's dispatched kernels beside the native header build
    infilljoint_link_batch_kernels(${b})
    target_compile_definitions(${b} PRIVATE INFILLJOINT_BENCH_DISPATCH)
  endif()
  target_compile_options(${b} PRIVATE ${IJ_BENCH_FLAGS})
  if(OpenMP_CXX_FOUND)
    target_link_libraries(${b} PRIVATE OpenMP::OpenMP_CXX)
  else()
    target_compile_options(${b} PRIVATE -fopenmp-simd)
    target_compile_definitions(${b} PRIVATE INFILLJOINT_OPENMP_SIMD)
  endif()
endforeach()
string(REPLACE ";" " " IJ_BENCH_FLAGS_STR "${IJ_BENCH_FLAGS}")
file(WRITE ${CMAKE_CURRENT_BINARY_DIR}/bench_flags.txt
  "${CMAKE_CXX_COMPILER_ID} ${CMAKE_CXX_COMPILER_VERSION}\n${IJ_BENCH_FLAGS_STR} ${OpenMP_CXX_FLAGS}\n")
include(${CMAKE_CURRENT_SOURCE_DIR}/bench_tangent.cmake)
