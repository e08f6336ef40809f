# observer tests: vd_test(...)
