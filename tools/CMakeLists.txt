add_library(vd_tools scene.cpp initial_grains.cpp state_file.cpp checkpoint_file.cpp world.cpp runner.cpp sweep.cpp sweep_run.cpp summary.cpp)
target_include_directories(vd_tools PUBLIC ${CMAKE_BINARY_DIR}/generated)
find_package(ZLIB REQUIRED)  # CRC-32 of the checkpoints' parts
target_link_libraries(vd_tools PUBLIC vd_geometry vd_observables tomlplusplus::tomlplusplus fmt::fmt ZLIB::ZLIB Eigen3::Eigen)

add_executable(vibrodem vibrodem.cpp)
target_link_libraries(vibrodem PRIVATE vd_tools CLI11::CLI11)
set_target_properties(vibrodem PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR})
