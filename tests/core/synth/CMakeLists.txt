plantnerf_add_test(MODULE synth NAME plant SRCS plant_test.cc DEPS plantnerf_synth)
plantnerf_add_test(MODULE synth NAME trajectory SRCS trajectory_test.cc DEPS plantnerf_synth)
plantnerf_add_test(MODULE synth NAME bvh_regions SRCS bvh_regions_test.cc DEPS plantnerf_synth)
plantnerf_add_test(MODULE synth NAME region_rays SRCS region_rays_test.cc DEPS plantnerf_synth)
