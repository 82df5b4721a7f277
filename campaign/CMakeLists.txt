# Campaign engine library: design expansion, execution, SQLite store, surrogates, calibration.
# Verbs (campaign, query, export, surrogate, calibrate) live in campaign/app and are linked into `lpbf`.
file(GLOB_RECURSE LPBF_CAMPAIGN_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
list(FILTER LPBF_CAMPAIGN_SOURCES EXCLUDE REGEX "/campaign/app/")
if(LPBF_CAMPAIGN_SOURCES)
  add_library(lpbf_campaign STATIC ${LPBF_CAMPAIGN_SOURCES})
  set(_scope PUBLIC)
else()
  add_library(lpbf_campaign INTERFACE)
  set(_scope INTERFACE)
endif()
# Boost: header-only Boost.Random Sobol' sequence; OpenSSL: SHA-256 of training sets.
find_package(Boost REQUIRED)
find_package(OpenSSL REQUIRED COMPONENTS Crypto)
target_link_libraries(lpbf_campaign ${_scope} lpbf_solver SQLite::SQLite3 NLopt::nlopt MPI::MPI_CXX
                      Boost::headers OpenSSL::Crypto)
target_compile_definitions(lpbf_campaign ${_scope} LPBF_SCHEMA_DIR="${CMAKE_SOURCE_DIR}/results_schema")
