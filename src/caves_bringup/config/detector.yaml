# caves_vision/TagDetector parameters (docs/vision.md), loaded into the nodelet's private
# namespace. Validated when the nodelet loads: an invalid value refuses the load, naming it.
family: tag36h11          # libapriltag family
id_whitelist: []          # only these ids; [] = all (the robot launch files set the other's tag)
decimate: 2.0             # full-frame quad_decimate, >= 1
blur: 0.0                 # quad_sigma (px): Gaussian blur before quad detection; helps with noise
min_white_black_diff: 25  # tiles with less grey-level contrast are not searched (libapriltag: 5):
                          # 7x less CPU on textured frames; a tag needs > 25 levels of contrast
refine_edges: true        # snap the quad edges to the full-resolution gradient
decode_sharpening: 0.25   # sharpening of the decoded bits (blurry images)
min_decision_margin: 15.0 # weaker detections are dropped (false positives sit well below)
max_hamming: 1            # bits corrected, 0..3 (memory grows fast beyond 2)
threads: 1                # libapriltag worker threads, and OpenCV's (process-wide)
roi_tracking: true        # search windows around the last frame's tags first
estimate_pose: false      # tag pose from camera_info and config/vet.yaml's tag_size_m (the launch
                          # sets ~tag_size_m from it): the ground truth of real runs
# murky water (docs/vision.md, "Murky water"): a tracked window the plain search missed, and a
# full frame without every whitelisted tag (each id, and each tracked tag where it was), are
# searched again smoothed and stretched between their local black and white; a full frame
# still without a tag, in the mean of recent frames
low_contrast: true
low_contrast_smoothing_px: 1.5   # full frames' Gaussian against noise (windows: a quarter cell)
low_contrast_scale_px: 24.0      # full frames' radius of the local black and white
low_contrast_noise_sigmas: 4.0   # contrast under this many noise sigmas is not amplified
low_contrast_frames: 8           # frames in the (box) mean while searching (1: none)
code_tracking: true              # a tracked tag: followed by its edges, its code read there; if
                                 # that and the window passes miss it, looked for by its code
code_acquisition: true           # a whitelisted tag no full-frame pass found: looked for by its
                                 # code on the dark squares of the frame and the mean of frames
low_contrast_spread: true        # missing from low_contrast_frames frames in a row searched with
                                 # all four full-frame searches above: one of them a frame, in turn
diagnostics_min_rate_hz: 20.0   # input and detection rate expected by diagnostics
diagnostics_max_rate_hz: 60.0
