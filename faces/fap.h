#ifndef LABIAL_FACES_FAP_H_
#define LABIAL_FACES_FAP_H_

// MPEG-4 Facial Animation Parameters (ISO/IEC 14496-2) in the FAP 2.1 text format that players
// such as Greta and Xface read: a header line `2.1 NAME FPS FRAMES`, then per frame a line of 68
// mask bits (1: the FAP is set in this frame) and a line with the frame number (from 0) followed
// by the values of the set FAPs in FAP order, integers in FAP units (FAPU: a distance of the
// speaker's neutral face / 1024). Only the lip and jaw FAPs of the mapping are set (FapMap), in
// every frame; FAP 1 (viseme) and 2 (expression) never are.

#include <filesystem>
#include <string>
#include <vector>

#include "core/io/manifest.h"
#include "core/tracks.h"
#include "faces/face_map.h"

namespace labial::faces {

// The FAP units: the map's explicit values, else the template's markers (MW from the mouth
// corners, MNS from the nose base to the upper lip, or MNS = mns_over_mw * MW when the template
// has no nose-base marker). `template_source` names the template for messages (the manifest).
// Throws DataError when neither gives both units, saying what to add.
FapUnits ResolveFapUnits(const FapMap& map, const std::vector<TemplateMarker>& template_markers,
                         const std::string& template_source);

// The FAP file of `tracks` at their own rate.
std::string FapText(const ParamTracks& tracks, const FapMap& map, const SpeakerValues& speaker,
                    const FapUnits& units);

}  // namespace labial::faces

#endif  // LABIAL_FACES_FAP_H_
