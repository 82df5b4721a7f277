# One static library per stage folder would multiply link-order bookkeeping for no gain:
# the solver is one library whose sources are the stage folders' .cpp files.
# A new physics module is a new .cpp in its folder; the glob picks it up.
set(LPBF_SOLVER_DIRS base core neighbors dem sph laser kinetics metrics io run)
set(LPBF_SOLVER_SOURCES)
foreach(dir ${LPBF_SOLVER_DIRS})
  file(GLOB _src CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${dir}/*.cpp)
  list(APPEND LPBF_SOLVER_SOURCES ${_src})
endforeach()

# Solver identity (git describe) recorded in every summary and campaign attempt: regenerated at
# every build (cmake/git_version.cmake), so it names the commit actually built.
set(LPBF_VERSION_HEADER ${CMAKE_CURRENT_BINARY_DIR}/generated/lpbf_version.hpp)
add_custom_target(lpbf_version
  COMMAND ${CMAKE_COMMAND} -DSOURCE_DIR=${CMAKE_SOURCE_DIR} -DPROJECT_VERSION=${PROJECT_VERSION}
          -DINPUT=${CMAKE_CURRENT_SOURCE_DIR}/core/version.hpp.in -DOUTPUT=${LPBF_VERSION_HEADER}
          -P ${CMAKE_SOURCE_DIR}/cmake/git_version.cmake
  BYPRODUCTS ${LPBF_VERSION_HEADER}
  COMMENT "solver identity (git describe)")
# The kinetics material file (nose-curve constants written by scripts/fit-kinetics) is
# compiled in, so the solver needs no data files at run time; edits re-run the configure.
file(READ ${CMAKE_CURRENT_SOURCE_DIR}/kinetics/ti64_kinetics.toml LPBF_TI64_KINETICS_TOML)
configure_file(kinetics/ti64_kinetics_toml.hpp.in ${CMAKE_CURRENT_BINARY_DIR}/generated/ti64_kinetics_toml.hpp @ONLY)
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/kinetics/ti64_kinetics.toml)

# Scene hashes (SHA-256) in summary provenance.
find_package(OpenSSL REQUIRED COMPONENTS Crypto)

add_library(lpbf_solver STATIC ${LPBF_SOLVER_SOURCES})
add_dependencies(lpbf_solver lpbf_version)
target_include_directories(lpbf_solver PUBLIC ${CMAKE_SOURCE_DIR} ${CMAKE_CURRENT_BINARY_DIR}/generated)
target_link_libraries(lpbf_solver PUBLIC
  Eigen3::Eigen OpenMP::OpenMP_CXX tomlplusplus::tomlplusplus nlohmann_json::nlohmann_json fmt::fmt OpenSSL::Crypto
  ${HDF5_C_LIBRARIES})
target_include_directories(lpbf_solver SYSTEM PUBLIC ${HDF5_INCLUDE_DIRS})
target_compile_definitions(lpbf_solver PUBLIC ${HDF5_DEFINITIONS})
# The SPH pair loops vectorise only when sqrt need not set errno and masked-off lanes may compute
# a division or sqrt speculatively: nothing reads errno or enables floating-point traps. IEEE
# results, NaN and Inf are unchanged (unlike -ffast-math).
target_compile_options(lpbf_solver PRIVATE -fno-math-errno -fno-trapping-math)

# The executable: verbs live in solver/app (solve, bed, kinetics) and campaign/app.
file(GLOB LPBF_APP_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/app/*.cpp
                                             ${CMAKE_SOURCE_DIR}/campaign/app/*.cpp)
add_executable(lpbf ${LPBF_APP_SOURCES})
target_link_libraries(lpbf PRIVATE lpbf_campaign lpbf_solver CLI11::CLI11)
set_target_properties(lpbf PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR})

# The NLopt fit that writes kinetics/ti64_kinetics.toml (run it through scripts/fit-kinetics).
add_executable(fit_kinetics kinetics/tools/fit_kinetics.cpp)
target_link_libraries(fit_kinetics PRIVATE lpbf_solver NLopt::nlopt)
set_target_properties(fit_kinetics PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR})
