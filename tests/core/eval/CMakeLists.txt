plantnerf_add_test(MODULE eval NAME image_metrics SRCS image_metrics_test.cc DEPS plantnerf_eval)
plantnerf_add_test(MODULE eval NAME point_metrics SRCS point_metrics_test.cc DEPS plantnerf_eval)
plantnerf_add_test(MODULE eval NAME statistics SRCS statistics_test.cc DEPS plantnerf_eval)
# Issue 9: the evaluation protocol, the report writer and the pipeline's report stage.
plantnerf_add_test(MODULE eval NAME protocol SRCS protocol_test.cc DEPS plantnerf_eval)
plantnerf_add_test(MODULE eval NAME report_html SRCS report_html_test.cc DEPS plantnerf_eval)
if(TARGET plantnerf_pipeline)
  plantnerf_add_test(MODULE eval NAME report_stage SRCS report_stage_test.cc DEPS plantnerf_pipeline)
endif()
