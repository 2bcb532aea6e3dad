# The unseen world alone (no dataset formats): links bbc_unseen and common; the TUM reading of
# what it writes is checked with bbc_data.
bbc_add_test(NAME unseen/unseen_world_test SRCS unseen_world_test.cc DEPS bbc_unseen bbc_data bbc_common opencv_imgproc)
