# The reference host built against an installed infilljoint (the wheel or
# `cmake --install`): find_package(infilljoint) and the C ABI target only.
#   cmake -S examples/consumer -B build/consumer \
#         -Dinfilljoint_DIR=$(python -c "import infilljoint; print(infilljoint.get_cmake_dir())")
cmake_minimum_required(VERSION 3.18)
project(infilljoint_consumer LANGUAGES CXX)
find_package(infilljoint REQUIRED)
add_executable(block_host ${CMAKE_CURRENT_SOURCE_DIR}/../block_host.cpp)
target_link_libraries(block_host PRIVATE infilljoint::c_api)
target_compile_features(block_host PRIVATE cxx_std_17)
