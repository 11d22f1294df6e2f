# Every dependency is a Debian package (scripts/install-deps) found with find_package.
include(foresightLinkDependencies)
# Build-only: the command line of the foresight program.
find_package(CLI11 2 REQUIRED)

if(FORESIGHT_BUILD_TESTS)
  find_package(GTest REQUIRED)
endif()
find_package(benchmark QUIET)
