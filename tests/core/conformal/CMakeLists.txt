plantnerf_add_test(MODULE conformal NAME quantile SRCS quantile_test.cc DEPS plantnerf_conformal)
plantnerf_add_test(MODULE conformal NAME coverage SRCS coverage_test.cc DEPS plantnerf_conformal)
plantnerf_add_test(MODULE conformal NAME metrics SRCS metrics_test.cc DEPS plantnerf_conformal)
plantnerf_add_test(MODULE conformal NAME store SRCS store_test.cc DEPS plantnerf_conformal)
