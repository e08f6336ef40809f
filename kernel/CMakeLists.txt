add_library(vd_kernel grains.cpp contact_history.cpp neighbor_list.cpp integrator.cpp pair_partition.cpp engine.cpp engine_snapshot.cpp contact_kernel_scalar.cpp contact_kernel_simd.cpp)
target_include_directories(vd_kernel PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(vd_kernel PUBLIC OpenMP::OpenMP_CXX xsimd)
# GCC 12's own AVX-512 headers trip -Wmaybe-uninitialized in _mm512_sqrt_pd (a known false
# positive of the intrinsic's masked form), not in our code
set_source_files_properties(contact_kernel_simd.cpp PROPERTIES COMPILE_OPTIONS $<$<CXX_COMPILER_ID:GNU>:-Wno-maybe-uninitialized>)
