plantnerf_add_test(MODULE uncertainty NAME mc_dropout SRCS mc_dropout_test.cc DEPS plantnerf_uncertainty)
plantnerf_add_test(MODULE uncertainty NAME maps SRCS maps_test.cc DEPS plantnerf_uncertainty)
