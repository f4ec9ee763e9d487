plantnerf_add_test(MODULE eval NAME image_metrics SRCS image_metrics_test.cc DEPS plantnerf_eval)
plantnerf_add_test(MODULE eval NAME point_metrics SRCS point_metrics_test.cc DEPS plantnerf_eval)
plantnerf_add_test(MODULE eval NAME statistics SRCS statistics_test.cc DEPS plantnerf_eval)
# core/io/heatmap: until tests/core/io has its own CMakeLists.txt this test lives here. It links
# plantnerf_io when that target exists, else builds heatmap.cc itself (it needs util + OpenCV).
if(TARGET plantnerf_io)
  plantnerf_add_test(MODULE eval NAME heatmap SRCS heatmap_test.cc DEPS plantnerf_io ${OpenCV_LIBS})
else()
  plantnerf_add_test(MODULE eval NAME heatmap
    SRCS heatmap_test.cc ${CMAKE_CURRENT_SOURCE_DIR}/../../../core/io/heatmap.cc
    DEPS plantnerf_util ${OpenCV_LIBS})
endif()
