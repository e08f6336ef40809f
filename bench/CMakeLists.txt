add_executable(bench_engine bench_engine.cpp)
target_link_libraries(bench_engine PRIVATE vd_tools benchmark::benchmark)
target_compile_definitions(bench_engine PRIVATE VD_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

add_executable(speed_error speed_error.cpp)
target_link_libraries(speed_error PRIVATE vd_tools CLI11::CLI11)
target_compile_definitions(speed_error PRIVATE VD_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
