# ctest host_find_package: configure, build and run the consumer.
execute_process(COMMAND ${CMAKE_COMMAND} -S ${SRC} -B ${BIN} -Dinfilljoint_DIR=${IJ_DIR} -DCMAKE_BUILD_TYPE=Release
  RESULT_VARIABLE rc)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "configure against ${IJ_DIR} failed")
endif()
execute_process(COMMAND ${CMAKE_COMMAND} --build ${BIN} RESULT_VARIABLE rc)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "build failed")
endif()
execute_process(COMMAND ${BIN}/block_host incline --beta 35 --check RESULT_VARIABLE rc)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "block_host (installed package) failed")
endif()
