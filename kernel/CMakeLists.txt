add_library(vd_kernel grains.cpp contact_history.cpp neighbor_list.cpp engine.cpp)
target_include_directories(vd_kernel PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(vd_kernel PUBLIC OpenMP::OpenMP_CXX xsimd)
