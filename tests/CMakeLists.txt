# One test executable per area folder (tests/<area>/*.cpp -> test_<area>).
# Tests whose suite name starts with "Slow" are labelled `slow` and excluded from the
# default run (`scripts/test`); `scripts/test --all` runs them too.
include(GoogleTest)
# The reference data (measured melt pools, TTT-derived JMAK constants, packing fractions) lives
# beside the checkout in ../shared/data; a clone elsewhere points at it by the environment
# variable or -DLPBF_SHARED_DATA_DIR=... .
if(DEFINED ENV{LPBF_SHARED_DATA_DIR})
  set(_shared_data_default "$ENV{LPBF_SHARED_DATA_DIR}")
else()
  set(_shared_data_default "${CMAKE_SOURCE_DIR}/../shared/data")
endif()
set(LPBF_SHARED_DATA_DIR "${_shared_data_default}" CACHE PATH "reference data the tests compare against")
if(NOT EXISTS "${LPBF_SHARED_DATA_DIR}/ti64_jmak_n_k_derived_from_ttt.csv")
  message(WARNING "LPBF_SHARED_DATA_DIR=${LPBF_SHARED_DATA_DIR} holds no reference data: the tests "
                  "that compare against it will fail (set LPBF_SHARED_DATA_DIR to ../shared/data)")
endif()
file(GLOB _areas LIST_DIRECTORIES true CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*)
foreach(area_dir ${_areas})
  get_filename_component(area ${area_dir} NAME)
  if(IS_DIRECTORY ${area_dir} AND NOT area STREQUAL "fuzz")
    file(GLOB _src CONFIGURE_DEPENDS ${area_dir}/*.cpp)
    if(_src)
      add_executable(test_${area} ${_src})
      target_link_libraries(test_${area} PRIVATE lpbf_campaign lpbf_solver GTest::gtest_main GTest::gmock)
      target_compile_definitions(test_${area} PRIVATE
        LPBF_SOURCE_DIR="${CMAKE_SOURCE_DIR}" LPBF_SHARED_DATA_DIR="${LPBF_SHARED_DATA_DIR}"
        LPBF_BINARY="$<TARGET_FILE:lpbf>")
      add_dependencies(test_${area} lpbf)
      # g++ 12 warns on every member a designated initializer leaves at its default (fixed in 13);
      # tests set scenes that way (tests/support/scenes.hpp).
      target_compile_options(test_${area} PRIVATE -Wno-missing-field-initializers)
      gtest_discover_tests(test_${area} TEST_PREFIX "${area}." TEST_FILTER "-Slow*"
                           DISCOVERY_TIMEOUT 60 PROPERTIES LABELS "fast;${area}")
      gtest_discover_tests(test_${area} TEST_PREFIX "slow.${area}." TEST_FILTER "Slow*"
                           DISCOVERY_TIMEOUT 60 PROPERTIES LABELS "slow;${area}")
    endif()
  endif()
endforeach()

add_subdirectory(fuzz)
