add_subdirectory(plantnerf)
if(PLANTNERF_BUILD_GUI AND EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/plantnerf-viewer/CMakeLists.txt)
  add_subdirectory(plantnerf-viewer)
endif()
