plantnerf_add_test(MODULE volume NAME compositing SRCS compositing_test.cc DEPS plantnerf_volume)
plantnerf_add_test(MODULE volume NAME sampling SRCS sampling_test.cc DEPS plantnerf_volume)
