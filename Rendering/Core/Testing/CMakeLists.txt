sortlast_add_core_test(NAME TestImage
  SOURCES TestImage.cxx
  LIBRARIES SortLastRenderingCore)
