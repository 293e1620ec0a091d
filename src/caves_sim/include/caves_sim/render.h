// Render mode's image formation (docs/simulation.md, "Water"; the formulas are caves_sim/water.py's):
// a C interface, loaded by caves_sim.render through ctypes. Images are dense row-major arrays of
// width x height (float: grey levels before the camera; uint8: the camera's output).
#pragma once

#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

// One camera looking through one water (caves_sim.render.Formation).
typedef struct {
  double forward_fraction;   // eta
  double absorption_ratio;   // a / c = 1 - omega_0
  double backscatter_ratio;  // beta_B / c
  double veil_grey;          // B_inf
  double halo_px;            // the forward-scatter halo's standard deviation in pixels
  double lens_blur_px;       // the lens's Gaussian sigma
  double read_noise_grey;    // sensor noise variance = read^2 + shot_noise_gain * grey
  double shot_noise_gain;
  int jpeg_quality;          // 0: uncompressed
} caves_formation;

// Per pixel at range r, with c the beam attenuation there: transmission e^(-c r), the halo
// weight eta (e^(-a r) - e^(-c r)) and the veil B_inf (1 - e^(-beta_B r)). n values.
void caves_render_weights(const caves_formation* f, const float* c, int n, double range_m,
                          float* transmission, float* halo, float* veil);

// G_halo * source (width x height), blurred on cells of up to 8 x 8 px (the halo is smooth).
void caves_render_halo(const caves_formation* f, const float* source, int width, int height,
                       float* out);

// The camera: lens blur, shot and read noise (noise: unit normal, same size), 8 bits, JPEG.
void caves_render_finish(const caves_formation* f, const float* image, const float* noise,
                         int width, int height, uint8_t* out);

// How far beyond the tag's black square its formation reaches, in px: 3 lens-blur sigmas, the
// exposure's streak (px) and 2 px (the crop caves_render_tag forms the tag in).
double caves_render_reach(const caves_formation* f, const double streak[2]);

// The scene of one camera: its background formed at its range (direct signal and veil; its halo;
// the halo's source eta (e^(-a r) - e^(-c r)) J), the medium's c, and the noise of this frame;
// all width x height, both multiples of 8 (whole JPEG blocks; caves_sim.render checks).
typedef struct {
  int width, height;
  const float* c;
  const float* direct;
  const float* halo;
  const float* halo_source;
  const float* noise;
} caves_background;

// The tag seen at range_m: the premultiplied radiance black + (white - black) x reflectance over
// the pixels it covers (2x2 samples per pixel) of a bitmap of size x size cells (0 black, else
// white) whose black square (cells border .. size - border) has corners a, b, c, d at `corners`
// (pixel centres, x y pairs), smeared by `streak` (px) during the exposure, is formed into the
// finished frame `image` (uint8, width x height; the banked background) in place: within the
// JPEG-aligned crop around the tag the whole formation, beyond it the halo only (render.py).
void caves_render_tag(const caves_formation* f, const caves_background* bg,
                      const uint8_t* bitmap, int size, int border, const double corners[8],
                      double black_grey, double white_grey, double range_m,
                      const double streak[2], uint8_t* image);

#ifdef __cplusplus
}
#endif
