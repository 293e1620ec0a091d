<library path="lib/libcaves_vision_nodelet">
  <class name="caves_vision/TagDetector" type="caves_vision::TagDetectorNodelet"
         base_class_type="nodelet::Nodelet">
    <description>libapriltag tag detector with ROI tracking, publishing caves_msgs/TagDetectionArray.</description>
  </class>
</library>
