plantnerf_add_test(MODULE eval NAME image_metrics SRCS image_metrics_test.cc DEPS plantnerf_eval)
plantnerf_add_test(MODULE eval NAME point_metrics SRCS point_metrics_test.cc DEPS plantnerf_eval)
plantnerf_add_test(MODULE eval NAME statistics SRCS statistics_test.cc DEPS plantnerf_eval)
