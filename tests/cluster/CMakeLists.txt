# Tests that start a real single-node Slurm cluster (Debian's slurm-wlm + munge, installed by
# scripts/setup-deps). Labelled `cluster` and `slow`: `scripts/test --quick` skips them; without
# slurm-wlm they skip themselves.
set(plantnerf_cluster_test_deps "")
foreach(module ${PLANTNERF_CORE_MODULES})
  if(TARGET plantnerf_${module})
    list(APPEND plantnerf_cluster_test_deps plantnerf_${module})
  endif()
endforeach()
plantnerf_add_test(MODULE cluster NAME slurm_batch SRCS slurm_batch_test.cc
                   DEPS ${plantnerf_cluster_test_deps} LABELS cluster slow TIMEOUT 900)
add_dependencies(test_cluster_slurm_batch plantnerf)
set_property(TEST cluster/slurm_batch APPEND PROPERTY ENVIRONMENT
             "PLANTNERF_CLUSTER_SCRIPT=${CMAKE_CURRENT_SOURCE_DIR}/slurm_cluster.sh")
