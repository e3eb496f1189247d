sortlast_add_core_test(NAME TestDemoScene
  SOURCES TestDemoScene.cxx
  LIBRARIES SortLastFiltersCore)
