add_library(vd_geometry walls.cpp blade.cpp)
target_link_libraries(vd_geometry PUBLIC vd_kernel)
