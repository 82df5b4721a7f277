# One test executable per area folder (tests/<area>/*.cpp -> test_<area>).
# Tests whose suite name starts with "Slow" are labelled `slow` and excluded from the
# default run (`scripts/test`); `scripts/test --all` runs them too.
include(GoogleTest)
# The reference data the tests compare against (measured melt pools, TTT-derived JMAK constants,
# packing fractions) is part of the repository: data/, see data/README.md.
set(LPBF_DATA_DIR "${CMAKE_SOURCE_DIR}/data")
# Test folders mirror the source tree (tests/solver/sph/ tests solver/sph/): every folder that
# holds .cpp files directly becomes one executable, test_<path with _>, whose tests are named
# <path with .>.<Suite>.<Test> and labelled with the path (e.g. -L solver_sph).
file(GLOB_RECURSE _test_sources CONFIGURE_DEPENDS RELATIVE ${CMAKE_CURRENT_SOURCE_DIR}
     ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
set(_areas "")
foreach(src ${_test_sources})
  get_filename_component(dir ${src} DIRECTORY)
  if(dir AND NOT dir MATCHES "^(fuzz|support|sanitizer)(/|$)")
    list(APPEND _areas ${dir})
  endif()
endforeach()
list(REMOVE_DUPLICATES _areas)
foreach(dir ${_areas})
  string(REPLACE "/" "_" area ${dir})
  string(REPLACE "/" "." prefix ${dir})
  file(GLOB _src CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${dir}/*.cpp)
  add_executable(test_${area} ${_src})
  target_link_libraries(test_${area} PRIVATE lpbf_campaign lpbf_solver GTest::gtest_main GTest::gmock)
  target_compile_definitions(test_${area} PRIVATE
    LPBF_SOURCE_DIR="${CMAKE_SOURCE_DIR}" LPBF_DATA_DIR="${LPBF_DATA_DIR}"
    LPBF_BINARY="$<TARGET_FILE:lpbf>")
  add_dependencies(test_${area} lpbf)
  # g++ 12 warns on every member a designated initializer leaves at its default (fixed in 13);
  # tests set scenes that way (tests/support/scenes.hpp).
  target_compile_options(test_${area} PRIVATE -Wno-missing-field-initializers)
  gtest_discover_tests(test_${area} TEST_PREFIX "${prefix}." TEST_FILTER "-Slow*"
                       DISCOVERY_TIMEOUT 60 PROPERTIES LABELS "fast;${area}")
  gtest_discover_tests(test_${area} TEST_PREFIX "slow.${prefix}." TEST_FILTER "Slow*"
                       DISCOVERY_TIMEOUT 60 PROPERTIES LABELS "slow;${area}")
endforeach()

if(LPBF_BUILD_FUZZ OR LPBF_FUZZ)
  add_subdirectory(fuzz)
endif()

# Script tests: the Slurm example as sbatch runs it, an installed lpbf that finds its files, the plots.
add_test(NAME scripts.SlurmFindsTheCheckoutFromTheSubmitDir
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/scripts/slurm_submit_dir.sh ${CMAKE_SOURCE_DIR})
add_test(NAME scripts.InstalledLpbfFindsItsScriptsAndData
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/scripts/install_prefix.sh ${CMAKE_BINARY_DIR})
add_test(NAME scripts.PlotsShowTheirCampaignInMmPerSecondAndLackOfFusionOnlyOnPowder
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/scripts/plot_traps.sh ${CMAKE_BINARY_DIR} ${CMAKE_SOURCE_DIR})
set_tests_properties(scripts.SlurmFindsTheCheckoutFromTheSubmitDir scripts.InstalledLpbfFindsItsScriptsAndData
                     scripts.PlotsShowTheirCampaignInMmPerSecondAndLackOfFusionOnlyOnPowder
                     PROPERTIES LABELS "fast;scripts")
