# bubbly study (issue 6): the points of a study file and the errors against the reference.
bubbly_add_test(test_study SOURCES test_study.cpp LIBS bubbly_framework)
