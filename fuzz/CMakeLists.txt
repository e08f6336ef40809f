# libFuzzer targets (cmake -DCMAKE_CXX_COMPILER=clang++-14 -DCMAKE_BUILD_TYPE=Fuzz): the scene
# parser, the initial_csv reader, a checkpoint's restore of the engine and of the observers,
# the sweep file.
# `ctest -L fuzz` runs each for VIBRODEM_FUZZ_SECONDS on its seed corpus and every input that ever crashed it
# (fuzz/regressions/TARGET/); docs/testing.md says how to run them longer.
set(VIBRODEM_FUZZ_SECONDS 60 CACHE STRING "seconds each fuzz target runs under ctest -L fuzz")
foreach(target fuzz_scene fuzz_csv fuzz_restore fuzz_observers fuzz_sweep)
  add_executable(${target} ${target}.cpp)
  target_link_libraries(${target} PRIVATE vd_tools)
  target_compile_definitions(${target} PRIVATE VD_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  target_link_options(${target} PRIVATE -fsanitize=fuzzer)
  set(corpus ${CMAKE_CURRENT_BINARY_DIR}/corpus/${target})
  file(MAKE_DIRECTORY ${corpus})
  # the first directory collects what the run finds; the others seed it (the scene parser
  # with the shipped scenes)
  if(target STREQUAL "fuzz_scene")
    set(seeds ${PROJECT_SOURCE_DIR}/scenes)
  elseif(target STREQUAL "fuzz_sweep")
    set(seeds ${PROJECT_SOURCE_DIR}/sweeps)
  else()
    set(seeds ${CMAKE_CURRENT_SOURCE_DIR}/seeds/${target})
  endif()
  add_test(NAME ${target}
           COMMAND ${target} -max_total_time=${VIBRODEM_FUZZ_SECONDS} -rss_limit_mb=4096 -timeout=10
                   -artifact_prefix=${CMAKE_CURRENT_BINARY_DIR}/${target}- ${corpus} ${seeds}
                   ${CMAKE_CURRENT_SOURCE_DIR}/regressions/${target})
  set_tests_properties(${target} PROPERTIES LABELS fuzz TIMEOUT 600)
endforeach()
