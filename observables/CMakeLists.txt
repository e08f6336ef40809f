add_library(vd_observables bed_summary.cpp h5.cpp)
target_link_libraries(vd_observables PUBLIC vd_geometry)
target_include_directories(vd_observables PUBLIC ${HDF5_INCLUDE_DIRS})
target_link_libraries(vd_observables PUBLIC ${HDF5_C_LIBRARIES})
