# Example hosts (docs/block-code.md). The block host links only the C ABI
# (infilljoint::c_api); reference_path uses the C++ drivers to write the
# paths the host is checked against.
add_executable(block_host block_host.cpp)
target_link_libraries(block_host PRIVATE infilljoint::c_api)
target_compile_features(block_host PRIVATE cxx_std_17)

# The implicit host (docs/implicit.md): Newton's method with the consistent
# tangent through the C ABI; the C++ driver gives the reference path.
add_executable(newton_host newton_host.cpp)
target_link_libraries(newton_host PRIVATE infilljoint::c_api infilljoint::infilljoint)
target_compile_features(newton_host PRIVATE cxx_std_17)

add_executable(reference_path reference_path.cpp)
target_link_libraries(reference_path PRIVATE infilljoint::infilljoint)

# The checks run under ctest from the top build folder when
# INFILLJOINT_BUILD_TESTS is on, else from <build>/examples.
enable_testing()
if(TRUE)
  set(_ref ${CMAKE_CURRENT_BINARY_DIR}/ref)
  file(MAKE_DIRECTORY ${_ref})
  add_test(NAME host_reference_paths
    COMMAND $<TARGET_FILE:reference_path> cnl 1.0 2.0 ${_ref}/cnl.csv)
  add_test(NAME host_reference_paths_cns
    COMMAND $<TARGET_FILE:reference_path> cns 1.0 2.0 ${_ref}/cns.csv 5.0)
  set_tests_properties(host_reference_paths host_reference_paths_cns PROPERTIES FIXTURES_SETUP host_refs)

  # Direct shear, CNL and CNS: the host converges to the driver path as the
  # shear rate falls (the error must fall with the rate and end below 1 %).
  add_test(NAME host_direct_shear_cnl
    COMMAND block_host convergence --mode cnl --reference ${_ref}/cnl.csv --rates 0.1,0.01,0.001 --check 1e-3)
  add_test(NAME host_direct_shear_cns
    COMMAND block_host convergence --mode cns --K 5 --reference ${_ref}/cns.csv --rates 0.1,0.01,0.001 --check 1e-3)
  set_tests_properties(host_direct_shear_cnl host_direct_shear_cns PROPERTIES FIXTURES_REQUIRED host_refs)

  # Block on an inclined joint (phi = 29 deg): at rest below, sliding at
  # g (sin b - cos b tan phi) above.
  # A 10 MPa column, joint pre-sheared onto the line: exact Coulomb sliding
  # above phi, rest below; from a virgin joint (pre-peak): rest below phi,
  # sliding within 10 % of the Coulomb acceleration above.
  add_test(NAME host_incline_below_phi COMMAND block_host incline --beta 25 --check)
  add_test(NAME host_incline_above_phi COMMAND block_host incline --beta 35 --check)
  add_test(NAME host_incline_virgin_below_phi COMMAND block_host incline --beta 25 --start virgin --check)
  add_test(NAME host_incline_virgin_above_phi COMMAND block_host incline --beta 35 --start virgin --check)

  # 10^5 contacts through ij_step_batch (timing printed, not asserted).
  add_test(NAME host_many_contacts COMMAND block_host many --contacts 100000 --steps 3)

  # Implicit direct shear, load steps of 0.05-0.5 mm: Newton converges in
  # every step, quadratically near the solution (r_k+1 <= r_k^2), and the path
  # approaches drive's as the load steps are refined.
  add_test(NAME host_newton_cnl COMMAND newton_host --mode cnl --check)
  add_test(NAME host_newton_cns COMMAND newton_host --mode cns --K 5 --check)
  add_test(NAME host_newton_eccentric COMMAND newton_host --mode cnl --eccentric 30 --points 7 --check)
  add_test(NAME host_newton_cns_extended COMMAND newton_host --mode cns --K 5 --extended --check)
endif()

# The same host against the installed Python package (find_package), when a
# Python with infilljoint is around at configure time.
find_program(IJ_PYTHON NAMES python3 python HINTS ${CMAKE_SOURCE_DIR}/.venv/bin NO_DEFAULT_PATH)
if(NOT IJ_PYTHON)
  find_program(IJ_PYTHON NAMES python3 python)
endif()
if(IJ_PYTHON)
  execute_process(COMMAND ${IJ_PYTHON} -c "import infilljoint; print(infilljoint.get_cmake_dir())"
    OUTPUT_VARIABLE IJ_INSTALLED_CMAKE_DIR OUTPUT_STRIP_TRAILING_WHITESPACE ERROR_QUIET RESULT_VARIABLE _ij_rc)
  if(_ij_rc EQUAL 0 AND IJ_INSTALLED_CMAKE_DIR)
    set(_c ${CMAKE_CURRENT_BINARY_DIR}/consumer)
    add_test(NAME host_find_package
      COMMAND ${CMAKE_COMMAND} -DSRC=${CMAKE_CURRENT_SOURCE_DIR}/consumer -DBIN=${_c}
        -DIJ_DIR=${IJ_INSTALLED_CMAKE_DIR} -P ${CMAKE_CURRENT_SOURCE_DIR}/consumer/run.cmake)
  endif()
endif()
