# Ceres::ceres with the reference BLAS and LAPACK (LAPACK::LAPACK) in place of
# the ATLAS libraries Debian's Ceres config names (the top CMakeLists and the
# installed cpdipConfig.cmake both include it, after find_package(Ceres) and
# find_package(LAPACK))
get_target_property(_cpdip_ceres_libs Ceres::ceres INTERFACE_LINK_LIBRARIES)
if(_cpdip_ceres_libs)
  list(FILTER _cpdip_ceres_libs EXCLUDE REGEX "(blas|lapack|atlas)[^/]*$")
  set_target_properties(Ceres::ceres PROPERTIES INTERFACE_LINK_LIBRARIES
                        "${_cpdip_ceres_libs};LAPACK::LAPACK")
endif()
unset(_cpdip_ceres_libs)
