# Fuzz targets for every parser of user input (issue 9). Each target has two builds:
#  - replay_<target>: any compiler; a ctest replays tests/fuzz/corpus/<target> (seeds and
#    regression inputs of every crash found) plus the shipped designs.
#  - fuzz_<target>:  clang with -DLPBF_FUZZ=ON (libFuzzer + ASan/UBSan), run by scripts/fuzz.
# A target compiles the campaign parser's own sources and links the solver library: the scene
# schema is composed from the module table, so every scene reader needs the modules' key
# declarations. Adding a target: one line lpbf_fuzz_target().
set(LPBF_FUZZ_TARGETS "")
function(lpbf_fuzz_target name)
  set(LPBF_FUZZ_TARGETS ${LPBF_FUZZ_TARGETS} ${name} PARENT_SCOPE)
  list(TRANSFORM ARGN PREPEND ${CMAKE_SOURCE_DIR}/)
  set(deps lpbf_solver Eigen3::Eigen tomlplusplus::tomlplusplus nlohmann_json::nlohmann_json fmt::fmt NLopt::nlopt)
  if(LPBF_FUZZ)
    add_executable(fuzz_${name} fuzz_${name}.cpp ${ARGN})
    target_link_options(fuzz_${name} PRIVATE -fsanitize=fuzzer)
    set(tgt fuzz_${name})
  else()
    add_executable(replay_${name} fuzz_${name}.cpp replay_main.cpp ${ARGN})
    add_test(NAME fuzz.replay.${name}
             COMMAND replay_${name} ${CMAKE_CURRENT_SOURCE_DIR}/corpus/${name} ${CMAKE_SOURCE_DIR}/designs)
    set_tests_properties(fuzz.replay.${name} PROPERTIES LABELS "fast;fuzz")
    set(tgt replay_${name})
  endif()
  target_include_directories(${tgt} PRIVATE ${CMAKE_SOURCE_DIR} ${CMAKE_BINARY_DIR}/solver/generated)
  target_link_libraries(${tgt} PRIVATE ${deps})
endfunction()

lpbf_fuzz_target(scene_toml)
lpbf_fuzz_target(set_override)
lpbf_fuzz_target(design_toml campaign/design.cpp campaign/expr.cpp)
lpbf_fuzz_target(calibration_toml campaign/calibrate/calibration_file.cpp campaign/calibrate/units.cpp campaign/calibrate/optimizer.cpp)
lpbf_fuzz_target(measured_csv campaign/calibrate/measured_data.cpp)
lpbf_fuzz_target(history_csv)

# scripts/fuzz reads the list from here.
file(WRITE ${CMAKE_BINARY_DIR}/fuzz_targets.txt "${LPBF_FUZZ_TARGETS}")
