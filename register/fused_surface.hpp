#pragma once
// The 3D fused view of thesis figs. 7.25/7.26: the AFM height map as a surface
// textured by the registered SEM scan, as a glTF 2.0 document (one textured
// mesh, buffers and texture embedded as data URIs: opens in Blender, MeshLab,
// three.js viewers) and as a rendered PNG from this file's own z-buffer
// rasteriser (orthographic, Lambert shading of the texture).

#include <Eigen/Core>
#include <string>

#include "core/opencv_adapt.hpp"

namespace mrnav::reg {

struct FusedSurface {
  cv::Mat height;   // CV_32F, the AFM's values (any unit; NaN allowed: set to the minimum)
  cv::Mat texture;  // CV_32F in [0, 1] on the same grid (the SEM warped onto it); NaN: uncovered
  double pixel_size_x = 1.0, pixel_size_y = 1.0;  // lateral units per pixel (m where known, else 1)
  // Heights are drawn exaggerated so that their range spans this fraction of the
  // larger lateral extent (AFM heights are nm over um; the thesis figures do the same).
  double relief_fraction = 0.15;
  int max_vertices_per_side = 256;  // the mesh is the height map decimated to at most this
};

// height: the AFM scan's levelled values; texture_f32 in [0, 1] on its own grid;
// T_height_texture maps texture pixels to height pixels (the registration's
// transform when the AFM is the base, its inverse when the AFM is the target).
FusedSurface make_fused_surface(const cv::Mat& height_f32, const cv::Mat& texture_f32, const Eigen::Matrix3d& T_height_texture,
                                double pixel_size_x, double pixel_size_y);

// The glTF 2.0 JSON text (.gltf), self-contained.
std::string fused_surface_gltf(const FusedSurface& surface);

struct SurfaceView {
  double azimuth_deg = 35.0;    // about the vertical axis, from the image's +x towards +y
  double elevation_deg = 40.0;  // above the surface plane
  int width_px = 1000, height_px = 750;
};
// CV_8UC3 (BGR): the textured, shaded surface on a white background.
cv::Mat render_fused_surface(const FusedSurface& surface, const SurfaceView& view = {});

}  // namespace mrnav::reg
