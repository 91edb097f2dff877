# Third-party dependencies that have no CMake package of their own on Debian and so
# are found through pkg-config as imported targets. The installed package config
# (simhumanConfig.cmake.in) includes this same file, so an exported target that
# links one of them resolves in a consumer's project exactly as in this build.
#
#   PkgConfig::simhuman_epoxy   libepoxy (OpenGL / EGL entry points), for simhuman::render
#
# simhuman_find_epoxy(<REQUIRED|QUIET>) sets simhuman_epoxy_FOUND.
macro(simhuman_find_epoxy mode)
  if(NOT TARGET PkgConfig::simhuman_epoxy)
    find_package(PkgConfig ${mode})
    if(PKG_CONFIG_FOUND)
      pkg_check_modules(simhuman_epoxy ${mode} IMPORTED_TARGET epoxy)
    endif()
  endif()
  if(TARGET PkgConfig::simhuman_epoxy)
    set(simhuman_epoxy_FOUND TRUE)
  else()
    set(simhuman_epoxy_FOUND FALSE)
  endif()
endmacro()
