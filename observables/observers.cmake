# observer sources: target_sources(vd_observables PRIVATE ...)
target_sources(vd_observables PRIVATE
  ${CMAKE_CURRENT_LIST_DIR}/multi_tau.cpp
  ${CMAKE_CURRENT_LIST_DIR}/slow_component.cpp
  ${CMAKE_CURRENT_LIST_DIR}/spectrum.cpp
  ${CMAKE_CURRENT_LIST_DIR}/covariance.cpp
  ${CMAKE_CURRENT_LIST_DIR}/displacement_histogram.cpp
  ${CMAKE_CURRENT_LIST_DIR}/angles.cpp
  ${CMAKE_CURRENT_LIST_DIR}/far_collective.cpp
  ${CMAKE_CURRENT_LIST_DIR}/crystal_order.cpp)
