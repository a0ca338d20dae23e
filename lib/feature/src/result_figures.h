// The last steps shared by both strategies, on a filled-in ApexResult: the canonical face
// order and the quality figures derived from the faces' normals.
#ifndef CALIB_FEATURE_SRC_RESULT_FIGURES_H_
#define CALIB_FEATURE_SRC_RESULT_FIGURES_H_

#include "calib/feature/apex.h"

namespace calib::feature::internal {

// Renumbers the faces (and the rotation's columns) cyclically so that column 0 of the
// rotation has the largest scanner-x component: the canonical order of apex.h.
void CanonicalizeFaces(ApexResult* result);

// Sets face_angles_deg, orthogonality_error_deg and condition_number from the faces'
// independently fitted normals.
void FillFaceAngles(ApexResult* result);

}  // namespace calib::feature::internal

#endif  // CALIB_FEATURE_SRC_RESULT_FIGURES_H_
