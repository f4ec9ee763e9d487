if(TARGET plantnerf_render)
  plantnerf_add_test(MODULE render NAME context SRCS context_test.cc DEPS plantnerf_render)
  plantnerf_add_test(MODULE render NAME rasterizer SRCS rasterizer_test.cc DEPS plantnerf_render plantnerf_synth)
endif()
