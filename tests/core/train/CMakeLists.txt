plantnerf_add_test(MODULE train NAME losses SRCS losses_test.cc DEPS plantnerf_train)
plantnerf_add_test(MODULE train NAME adam SRCS adam_test.cc DEPS plantnerf_train)
plantnerf_add_test(MODULE train NAME presets_options SRCS presets_options_test.cc DEPS plantnerf_train)
