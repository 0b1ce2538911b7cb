# C and C++ tests, run by ctest.
add_executable(test_core cpp/test_core.cpp)
target_link_libraries(test_core PRIVATE infilljoint)
add_test(NAME core COMMAND test_core)

add_executable(test_c_abi c/test_c_abi.c)
target_link_libraries(test_c_abi PRIVATE infilljoint_c)
if(UNIX)
  target_link_libraries(test_c_abi PRIVATE m)  # the C test uses <math.h>
endif()
set_target_properties(test_c_abi PROPERTIES C_STANDARD 99)
add_test(NAME c_abi COMMAND test_c_abi)
