plantnerf_add_test(MODULE pipeline NAME record_file SRCS record_file_test.cc DEPS plantnerf_pipeline)
plantnerf_add_test(MODULE pipeline NAME stage_runner SRCS stage_runner_test.cc DEPS plantnerf_pipeline)
plantnerf_add_test(MODULE pipeline NAME manifest SRCS manifest_test.cc DEPS plantnerf_pipeline)
plantnerf_add_test(MODULE pipeline NAME region_mesh SRCS region_mesh_test.cc DEPS plantnerf_pipeline)
