include(GoogleTest)
function(vd_test name label)
  add_executable(${name} ${ARGN})
  target_link_libraries(${name} PRIVATE ${VD_TEST_LIBS} GTest::gtest_main)
  gtest_discover_tests(${name} PROPERTIES LABELS ${label} DISCOVERY_TIMEOUT 60)
endfunction()
set(VD_TEST_LIBS vd_geometry vd_observables)
vd_test(test_contact_history unit test_contact_history.cpp)
vd_test(test_two_body validation test_two_body.cpp)
vd_test(test_collision_scheme validation test_collision_scheme.cpp)
vd_test(test_walls validation test_walls.cpp)
vd_test(test_bed validation test_bed.cpp)
vd_test(test_blade validation test_blade.cpp)
target_link_libraries(test_blade PRIVATE vd_tools)
vd_test(test_scene unit test_scene.cpp)
target_link_libraries(test_scene PRIVATE vd_tools)
target_compile_definitions(test_scene PRIVATE VD_SOURCE_DIR="${PROJECT_SOURCE_DIR}" VD_RUNNER="$<TARGET_FILE:vibrodem>")
add_dependencies(test_scene vibrodem)
include(${CMAKE_CURRENT_SOURCE_DIR}/observers.cmake)
vd_test(test_kernel unit test_kernel.cpp)
vd_test(test_h5md unit test_h5md.cpp)
# the H5MD file as Python readers see it (h5py, MDAnalysis), its XDMF companion, tools/plot.py
add_executable(write_sample_h5md write_sample_h5md.cpp)
target_link_libraries(write_sample_h5md PRIVATE vd_observables)
add_test(NAME h5md_python
         COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/check_h5md.py
                 $<TARGET_FILE:write_sample_h5md> ${PROJECT_SOURCE_DIR}/tools/plot.py
                 ${CMAKE_CURRENT_BINARY_DIR}/h5md_python)
set_tests_properties(h5md_python PROPERTIES LABELS unit)
vd_test(test_runner unit test_runner.cpp)
target_link_libraries(test_runner PRIVATE vd_tools)
target_compile_definitions(test_runner PRIVATE VD_RUNNER="$<TARGET_FILE:vibrodem>")
add_dependencies(test_runner vibrodem)
vd_test(test_sweep unit test_sweep.cpp)
target_link_libraries(test_sweep PRIVATE vd_tools)
# the Slurm backend against a real one-node Slurm (root, slurm-wlm and munge: tools/setup.sh
# --slurm); run alone with ctest -L slurm, left out of the default run with -LE slurm
add_test(NAME slurm_sweep COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/slurm/test_slurm_sweep.sh $<TARGET_FILE:vibrodem>)
set_tests_properties(slurm_sweep PROPERTIES LABELS slurm TIMEOUT 900)
# the paper's figures from a small real sweep (tools/paper_figures.py)
add_test(NAME paper_figures COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/test_paper_figures.sh $<TARGET_FILE:vibrodem>
         ${PROJECT_SOURCE_DIR} ${CMAKE_CURRENT_BINARY_DIR}/paper_figures)
set_tests_properties(paper_figures PROPERTIES LABELS unit TIMEOUT 300)
target_compile_definitions(test_sweep PRIVATE VD_RUNNER="$<TARGET_FILE:vibrodem>")
add_dependencies(test_sweep vibrodem)
# the null test of C(Theta_c, theta) against random walks (tools/covariance_null.py)
add_test(NAME covariance_null COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/test_covariance_null.py)
set_tests_properties(covariance_null PROPERTIES LABELS unit)
# the onset statistics (one phi_c against one N_c; a pour's state its own) on pours drawn from known laws (tools/onset_stats.py)
add_test(NAME onset_fit COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/test_onset_fit.py)
set_tests_properties(onset_fit PROPERTIES LABELS unit)
# the XDMF companions of run and fill as ParaView's default reader opens them (pvpython:
# tools/setup.sh --paraview); run alone with ctest -L paraview, left out of the default run
add_test(NAME paraview_xdmf COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/paraview/test_paraview.sh $<TARGET_FILE:vibrodem>
         ${PROJECT_SOURCE_DIR} ${CMAKE_CURRENT_BINARY_DIR}/paraview_xdmf)
set_tests_properties(paraview_xdmf PROPERTIES LABELS paraview TIMEOUT 300)
vd_test(test_hard_cases validation test_hard_cases.cpp)
target_link_libraries(test_hard_cases PRIVATE vd_tools)
target_compile_definitions(test_hard_cases PRIVATE VD_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
# the command line: bad input exits 2 naming the file and the item, writes nothing
add_test(NAME cli COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/test_cli.sh $<TARGET_FILE:vibrodem>
         ${PROJECT_SOURCE_DIR} ${CMAKE_CURRENT_BINARY_DIR}/cli)
set_tests_properties(cli PROPERTIES LABELS unit TIMEOUT 120
                     ENVIRONMENT "LSAN_OPTIONS=suppressions=${CMAKE_CURRENT_SOURCE_DIR}/lsan_hdf5.supp")
# hostile files and paths refused before anything runs; a damaged sweep still summarizes
add_test(NAME hostile_input COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/test_hostile_input.sh $<TARGET_FILE:vibrodem>
         ${PROJECT_SOURCE_DIR} ${CMAKE_CURRENT_BINARY_DIR}/hostile_input)
set_tests_properties(hostile_input PROPERTIES LABELS unit TIMEOUT 300
                     ENVIRONMENT "LSAN_OPTIONS=suppressions=${CMAKE_CURRENT_SOURCE_DIR}/lsan_hdf5.supp")
# a run whose output cannot be written: exit 4 with the file and the cause
add_test(NAME write_failure COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/test_write_failure.sh $<TARGET_FILE:vibrodem>
         ${PROJECT_SOURCE_DIR} ${CMAKE_CURRENT_BINARY_DIR}/write_failure)
set_tests_properties(write_failure PROPERTIES LABELS unit TIMEOUT 300
                     ENVIRONMENT "LSAN_OPTIONS=suppressions=${CMAKE_CURRENT_SOURCE_DIR}/lsan_hdf5.supp")
# a run killed by strace at its most fragile writes resumes bitwise (tests/test_kill_resume.sh)
add_test(NAME kill_resume COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/test_kill_resume.sh $<TARGET_FILE:vibrodem>
         ${PROJECT_SOURCE_DIR} ${CMAKE_CURRENT_BINARY_DIR}/kill_resume)
set_tests_properties(kill_resume PROPERTIES LABELS unit TIMEOUT 300
                     ENVIRONMENT "LSAN_OPTIONS=suppressions=${CMAKE_CURRENT_SOURCE_DIR}/lsan_hdf5.supp")
