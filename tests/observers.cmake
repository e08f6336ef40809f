# observer tests: vd_test(...)
vd_test(test_observers unit
  test_observers.cpp
  test_observers_msd.cpp
  test_observers_series.cpp
  test_observers_displacement.cpp
  test_observers_angles.cpp
  test_observers_crystal.cpp)
