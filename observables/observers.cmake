# observer sources: target_sources(vd_observables PRIVATE ...)
