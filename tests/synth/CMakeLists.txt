# The synthetic world alone: these tests link bbc_synth and common (no dataset formats, no HDF5).
foreach(name render mesh scene domain)
  bbc_add_test(NAME synth/${name}_test SRCS ${name}_test.cc DEPS bbc_synth bbc_common opencv_imgproc)
endforeach()
