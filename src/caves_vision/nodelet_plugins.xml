<library path="lib/libcaves_vision_nodelet">
  <class name="caves_vision/TagDetector" type="caves_vision::TagDetectorNodelet"
         base_class_type="nodelet::Nodelet">
    <description>libapriltag tag detector with ROI tracking, publishing caves_msgs/TagDetectionArray.</description>
  </class>
  <class name="caves_vision/CameraDriver" type="caves_vision::CameraDriverNodelet"
         base_class_type="nodelet::Nodelet">
    <description>USB camera through OpenCV (V4L2) or a video file: image_raw and camera_info.</description>
  </class>
</library>
