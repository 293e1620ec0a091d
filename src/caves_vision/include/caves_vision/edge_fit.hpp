// A tag found through the low-contrast stage, its black square fitted again on the linear image
// (docs/vision.md, "Murky water: the edges on the linear image").
//
// libapriltag refines each edge to the centroid of the grey's gradient across it. On the stage's
// stretched image (contrast.hpp) that centroid moves towards black, where the curve
// log(1 + k x) is steepest: measured on the murky photographs, the stage's corners lay inside
// the reference square by about 2 % of the side (0.3 % in clear water). Across a straight edge
// blurred by a symmetric point-spread function (the lens, the forward scatter) the gradient of
// the linear grey is symmetric about the edge, so its centroid there is the edge itself. Each
// edge is therefore fitted again on the smoothed linear region: at points along it, the centroid
// of the squared gradient (grey 1 px outside minus 1 px inside; only where the outside is
// brighter, as the white margin is than the black border) within half a bit cell of the edge,
// a line through those points by least squares, and the corners where the lines cross; then
// again from those corners (up to three rounds by default, until no corner moves 0.05 px), since
// a reach not centred on the edge cuts one tail of the gradient's profile and pulls the centroid
// towards the reach's middle. Measured on the murky photographs: the stage's corners then lie
// 0.3 % of the side inside the reference's, as in clear water.
#pragma once

#include <array>

#include <opencv2/core.hpp>

namespace caves_vision {

// corners: the black square's a, b, c, d (either winding) as x y pairs in `linear`'s
// pixel-centre coordinates; linear: CV_32F; cells_across: bit cells across the black square
// (8 for tag36h11), which a white margin a cell wide must frame. Returns false, leaving the
// corners as they were, if an edge has too few points, the lines do not cross, or a corner would
// move by more than two bit cells. Up to max_rounds rounds, fewer once no corner moves 0.05 px.
bool fit_edges(const cv::Mat& linear, int cells_across, std::array<double, 8>& corners,
               int max_rounds = 3);

}  // namespace caves_vision
