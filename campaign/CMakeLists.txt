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
target_link_libraries(lpbf_campaign ${_scope} lpbf_solver SQLite::SQLite3 NLopt::nlopt MPI::MPI_CXX)
target_compile_definitions(lpbf_campaign ${_scope} LPBF_SCHEMA_DIR="${CMAKE_SOURCE_DIR}/results_schema")
