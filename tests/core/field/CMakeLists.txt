plantnerf_add_test(MODULE field NAME encoding_mlp SRCS encoding_mlp_test.cc DEPS plantnerf_field)
plantnerf_add_test(MODULE field NAME field SRCS field_test.cc DEPS plantnerf_field)
plantnerf_add_test(MODULE field NAME occupancy_grid SRCS occupancy_grid_test.cc DEPS plantnerf_field)
