plantnerf_add_test(MODULE project NAME layout SRCS layout_test.cc DEPS plantnerf_project)
