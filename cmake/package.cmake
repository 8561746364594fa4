# `cpack -G DEB` in the build folder (docs/install.md): one Debian package of everything
# cmake/install.cmake installs, under /usr. Depends: the Debian -dev packages whose libraries the
# exported targets link (a host's find_package(pivot) finds them: cmake/pivotConfig.cmake.in),
# pkg-config for those found through it, and the run-time libraries of the programs as
# dpkg-shlibdeps reads them from the binaries (libtorch for pivot-train, for one).
set(CPACK_PACKAGE_NAME pivot)
set(CPACK_PACKAGE_VENDOR "pivot")
set(CPACK_PACKAGE_CONTACT "pivot developers")
set(CPACK_PACKAGE_VERSION ${PROJECT_VERSION})
set(CPACK_PACKAGE_DESCRIPTION_SUMMARY
  "contact-rich robot manipulation in a shelf: libraries, headers, CMake package, programs")
set(CPACK_PACKAGING_INSTALL_PREFIX /usr)
set(CPACK_DEBIAN_FILE_NAME DEB-DEFAULT)
set(CPACK_DEBIAN_PACKAGE_SECTION devel)
set(CPACK_DEBIAN_PACKAGE_SHLIBDEPS ON)
set(CPACK_STRIP_FILES ON)  # no debug information: programs and libraries (cmake/install.cmake)
set(PIVOT_DEB_DEPENDS
  libzstd-dev liblz4-dev libprotobuf-dev nlohmann-json3-dev libeigen3-dev  # logs, core, inference
  libembree-dev liburdfdom-dev libosmesa6-dev libpng-dev libfcl-dev        # sim
  coinor-libipopt-dev libpcl-dev libopencv-dev                             # core
  libfastrtps-dev libfastcdr-dev                                           # dds
  pkg-config)
list(JOIN PIVOT_DEB_DEPENDS ", " CPACK_DEBIAN_PACKAGE_DEPENDS)
include(CPack)
