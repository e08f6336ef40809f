add_executable(bench_engine bench_engine.cpp)
target_link_libraries(bench_engine PRIVATE vd_tools benchmark::benchmark)
target_compile_definitions(bench_engine PRIVATE VD_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
