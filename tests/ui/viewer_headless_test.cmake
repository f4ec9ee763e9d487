# ui/viewer_headless: plantnerf-viewer --headless writes a PNG of the full UI; --mode nonsense
# fails with exit code 2 and names the option.
file(REMOVE_RECURSE ${OUT})
file(MAKE_DIRECTORY ${OUT})
execute_process(COMMAND ${VIEWER} --headless --project ${OUT}/missing --mode u_ep --alpha 0.1
                --width 640 --height 400 --screenshot ${OUT}/shot.png
                RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
if(NOT rc EQUAL 0 OR NOT EXISTS ${OUT}/shot.png)
  message(FATAL_ERROR "headless screenshot failed (rc ${rc}): ${out} ${err}")
endif()
file(SIZE ${OUT}/shot.png size)
if(size LESS 5000)
  message(FATAL_ERROR "screenshot too small (${size} bytes): nothing drawn?")
endif()
execute_process(COMMAND ${VIEWER} --headless --mode nonsense --screenshot ${OUT}/bad.png
                RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
if(NOT rc EQUAL 2 OR NOT err MATCHES "--mode" OR EXISTS ${OUT}/bad.png)
  message(FATAL_ERROR "bad --mode: expected exit 2 naming --mode, got ${rc}: ${err}")
endif()
# The 3D view and the preview of a project with nothing in it still render; a bad --show names it.
foreach(show scene preview)
  execute_process(COMMAND ${VIEWER} --headless --project ${OUT}/missing --show ${show} --width 640
                  --height 400 --screenshot ${OUT}/${show}.png
                  RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
  if(NOT rc EQUAL 0 OR NOT EXISTS ${OUT}/${show}.png)
    message(FATAL_ERROR "--show ${show} on a missing project failed (rc ${rc}): ${out} ${err}")
  endif()
endforeach()
execute_process(COMMAND ${VIEWER} --headless --show nonsense --screenshot ${OUT}/bad_show.png
                RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
if(NOT rc EQUAL 2 OR NOT err MATCHES "--show" OR EXISTS ${OUT}/bad_show.png)
  message(FATAL_ERROR "bad --show: expected exit 2 naming --show, got ${rc}: ${err}")
endif()
# A bad in-process training background is refused before anything runs, naming the option.
execute_process(COMMAND ${VIEWER} --headless --project ${OUT}/missing --train --train-background 1,2
                --screenshot ${OUT}/bad_bg.png
                RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
if(NOT rc EQUAL 2 OR NOT err MATCHES "--train-background" OR EXISTS ${OUT}/bad_bg.png)
  message(FATAL_ERROR "bad --train-background: expected exit 2 naming it, got ${rc}: ${err}")
endif()
