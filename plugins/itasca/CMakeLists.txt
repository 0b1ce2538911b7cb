# The 3DEC/UDEC joint-model plugin jmodelinfilljoint<###> (docs/block-code.md,
# "3DEC plugin"): the shim jmodelinfilljoint.cpp with the C ABI linked in
# statically, portable flags (no -march=native), built against Itasca's SDK
# headers (ITASCA_JMODEL_SDK) or, for the tests, against the stand-in SDK.
set(ITASCA_JMODEL_SDK "" CACHE STRING
  "Include folder(s) of Itasca's joint-model SDK (jointmodel.h, state.h and the base headers they include)")
set(ITASCA_JMODEL_LIBRARIES "" CACHE STRING "Itasca's SDK libraries to link (e.g. jmodels007.lib;base007.lib)")
set(ITASCA_JMODEL_MAJOR 7 CACHE STRING
  "Itasca's joint-model interface version, the ### of the DLL name: 7 for 3DEC 7 (jmodels007), 9 for 3DEC 9.x (jmodels009)")

# Portable binaries: the project's flags (infilljoint_optimize) without
# -march=native, for the core and the shim alike; no FMA contraction, so the
# results do not depend on the CPU the DLL runs on (as the native build).
set(INFILLJOINT_NATIVE OFF)
function(infilljoint_portable target)
  infilljoint_optimize(${target})
  if(CMAKE_CXX_COMPILER_ID MATCHES "GNU|Clang")
    target_compile_options(${target} PRIVATE -ffp-contract=off)
  endif()
endfunction()

add_library(infilljoint_c_static STATIC ${PROJECT_SOURCE_DIR}/cpp/src/c_api.cpp)
infilljoint_link_batch_kernels(infilljoint_c_static)  # the batch kernels, one per instruction set
target_link_libraries(infilljoint_c_static PRIVATE infilljoint)
target_include_directories(infilljoint_c_static PUBLIC ${PROJECT_SOURCE_DIR}/cpp/include ${IJ_GENERATED_INCLUDE})
target_compile_definitions(infilljoint_c_static PUBLIC IJ_STATIC)
set_target_properties(infilljoint_c_static PROPERTIES POSITION_INDEPENDENT_CODE ON
  CXX_VISIBILITY_PRESET hidden VISIBILITY_INLINES_HIDDEN ON)
infilljoint_portable(infilljoint_c_static)

string(LENGTH "${ITASCA_JMODEL_MAJOR}" _len)
set(_major "${ITASCA_JMODEL_MAJOR}")
while(_len LESS 3)
  set(_major "0${_major}")
  math(EXPR _len "${_len} + 1")
endwhile()
# jointmodel.h: jmodel<name><###>, _debug in debug builds; the platform's
# prefix (none on Windows, lib on Linux, as Linux builds of 3DEC plugins are named).
set(IJ_JMODEL_FILE jmodelinfilljoint${_major})

# The plugin library against the SDK headers in `sdk` (a list of folders).
function(infilljoint_jmodel target sdk)
  add_library(${target} SHARED ${CMAKE_CURRENT_FUNCTION_LIST_DIR}/jmodelinfilljoint.cpp)
  target_include_directories(${target} PRIVATE ${sdk} ${CMAKE_CURRENT_FUNCTION_LIST_DIR})
  target_link_libraries(${target} PRIVATE infilljoint_c_static)
  target_compile_definitions(${target} PRIVATE IJ_JMODEL_MAJOR=${ITASCA_JMODEL_MAJOR})
  target_compile_features(${target} PRIVATE cxx_std_17)
  if(NOT WIN32)  # the SDK's base headers type Long as __int64 and leave the export tags undefined without it
    target_compile_definitions(${target} PRIVATE __LINUX)
  endif()
  set_target_properties(${target} PROPERTIES OUTPUT_NAME ${IJ_JMODEL_FILE} DEBUG_POSTFIX _debug
    CXX_VISIBILITY_PRESET hidden VISIBILITY_INLINES_HIDDEN ON)
  infilljoint_portable(${target})
endfunction()

if(ITASCA_JMODEL_SDK)
  infilljoint_jmodel(jmodelinfilljoint "${ITASCA_JMODEL_SDK}")
  target_link_libraries(jmodelinfilljoint PRIVATE ${ITASCA_JMODEL_LIBRARIES})
  install(TARGETS jmodelinfilljoint LIBRARY DESTINATION ${IJ_LIB_DIR} RUNTIME DESTINATION ${IJ_LIB_DIR})
endif()

if(INFILLJOINT_BUILD_TESTS AND UNIX)  # the test host loads the plugin with dlopen
  # The stand-in SDK (the host side of the interface) and the plugin against it.
  add_library(jmodels_standin SHARED sdk-standin/jointmodel.cpp)
  target_include_directories(jmodels_standin PUBLIC sdk-standin)
  target_compile_features(jmodels_standin PUBLIC cxx_std_17)
  infilljoint_jmodel(jmodelinfilljoint_standin ${CMAKE_CURRENT_SOURCE_DIR}/sdk-standin)
  set_target_properties(jmodelinfilljoint_standin PROPERTIES LIBRARY_OUTPUT_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR}/standin)
  target_link_libraries(jmodelinfilljoint_standin PRIVATE jmodels_standin)

  # The shim compiles against a second, minimal stand-in that declares only
  # the SDK names the shim may use (compile check: building it is the test).
  add_library(jmodelinfilljoint_min_sdk OBJECT jmodelinfilljoint.cpp)
  target_include_directories(jmodelinfilljoint_min_sdk PRIVATE sdk-standin-min ${CMAKE_CURRENT_SOURCE_DIR})
  target_link_libraries(jmodelinfilljoint_min_sdk PRIVATE infilljoint_c_static)
  target_compile_features(jmodelinfilljoint_min_sdk PRIVATE cxx_std_17)
  # ... and its header on its own.
  file(WRITE ${CMAKE_CURRENT_BINARY_DIR}/header_alone.cpp "#include \"jmodelinfilljoint.h\"\n")
  add_library(jmodelinfilljoint_header_alone OBJECT ${CMAKE_CURRENT_BINARY_DIR}/header_alone.cpp)
  target_include_directories(jmodelinfilljoint_header_alone PRIVATE sdk-standin-min ${CMAKE_CURRENT_SOURCE_DIR})
  target_link_libraries(jmodelinfilljoint_header_alone PRIVATE infilljoint_c_static)

  # The host: loads the plugin file by name and drives it as 3DEC does.
  add_executable(jmodel_host tests/jmodel_host.cpp)
  target_link_libraries(jmodel_host PRIVATE jmodels_standin infilljoint infilljoint_c ${CMAKE_DL_LIBS})
  target_include_directories(jmodel_host PRIVATE ${CMAKE_CURRENT_SOURCE_DIR} ${PROJECT_SOURCE_DIR}/examples)
  add_dependencies(jmodel_host jmodelinfilljoint_standin jmodelinfilljoint_min_sdk jmodelinfilljoint_header_alone)
  set(_plugin $<TARGET_FILE:jmodelinfilljoint_standin>)
  add_test(NAME jmodel_interface COMMAND jmodel_host interface ${_plugin})
  add_test(NAME jmodel_direct_shear COMMAND jmodel_host shear ${_plugin})
  add_test(NAME jmodel_host_states COMMAND jmodel_host states ${_plugin})
  add_test(NAME jmodel_save_restore COMMAND jmodel_host restore ${_plugin})
  add_test(NAME jmodel_incline COMMAND jmodel_host incline ${_plugin})
  add_test(NAME jmodel_incline_turned COMMAND jmodel_host incline_turned ${_plugin})

  # run()'s in-domain test against the plugin without it (ij_state3d_project
  # on every call): the same bits (tests/jmodel_inside.cpp).
  infilljoint_jmodel(jmodelinfilljoint_standin_ref ${CMAKE_CURRENT_SOURCE_DIR}/sdk-standin)
  target_compile_definitions(jmodelinfilljoint_standin_ref PRIVATE IJ_JMODEL_NO_INSIDE_TEST)
  set_target_properties(jmodelinfilljoint_standin_ref PROPERTIES LIBRARY_OUTPUT_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR}/standin-ref)
  target_link_libraries(jmodelinfilljoint_standin_ref PRIVATE jmodels_standin)
  add_executable(jmodel_inside tests/jmodel_inside.cpp)
  target_link_libraries(jmodel_inside PRIVATE jmodels_standin ${CMAKE_DL_LIBS})
  target_include_directories(jmodel_inside PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  add_dependencies(jmodel_inside jmodelinfilljoint_standin jmodelinfilljoint_standin_ref)
  add_test(NAME jmodel_inside COMMAND jmodel_inside ${_plugin} $<TARGET_FILE:jmodelinfilljoint_standin_ref>)

  # The independent stand-in (sdk-standin-indep/README.md): written apart from
  # the two above from the same public headers, with their include layout and
  # their Linux macro __LINUX (which the plugin must get from
  # infilljoint_jmodel, not from this library), and its own host.
  set(_indep ${CMAKE_CURRENT_SOURCE_DIR}/sdk-standin-indep)
  add_library(jmodels_indep SHARED ${_indep}/jmodels_indep.cpp)
  target_include_directories(jmodels_indep PUBLIC ${_indep} ${_indep}/jmodels/src)
  target_compile_definitions(jmodels_indep PRIVATE __LINUX JMODEL_LIB BASE_LIB)
  target_compile_features(jmodels_indep PUBLIC cxx_std_17)
  infilljoint_jmodel(jmodelinfilljoint_indep "${_indep};${_indep}/jmodels/src")
  target_compile_options(jmodelinfilljoint_indep PRIVATE -Wall -Wextra)
  set_target_properties(jmodelinfilljoint_indep PROPERTIES LIBRARY_OUTPUT_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR}/indep)
  target_link_libraries(jmodelinfilljoint_indep PRIVATE jmodels_indep)
  add_executable(jmodel_indep_host tests/jmodel_indep_host.cpp)
  target_compile_definitions(jmodel_indep_host PRIVATE __LINUX)
  target_link_libraries(jmodel_indep_host PRIVATE jmodels_indep ${CMAKE_DL_LIBS})
  add_dependencies(jmodel_indep_host jmodelinfilljoint_indep)
  add_test(NAME jmodel_indep_standin COMMAND jmodel_indep_host $<TARGET_FILE:jmodelinfilljoint_indep>)
endif()
