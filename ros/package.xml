<?xml version="1.0"?>
<package format="2">
  <name>bbcnet</name>
  <version>0.1.0</version>
  <description>BBC-Net C++: dense depth for SLAM</description>
  <maintainer email="bbcnet@example.org">BBC-Net C++</maintainer>
  <license>MIT</license>
</package>
