#pragma once
// Which capture in an audio file is which take: the rule `facecap audio import` places takes by
// and prep's sync stage matches pulse trains to takes by. A take can go in a capture with its
// frame count (or, for LTC, a timecode run that holds it); of those pairings the largest set is
// kept in which the takes' start differences on the tracker clock equal their captures' on the
// audio clock, within the recorder's drift. So an aborted capture that was never saved as a take,
// even one as long as the next take, is left over instead of taken.
#include <vector>

#include "core/progress.h"

namespace facecap::prep {

// A possible placement of a take in one file: take `take` (index into the take list) would have
// its frame 0 at `audio_s` in capture `capture`.
struct MatchCandidate {
  int take = 0;
  int capture = 0;
  double audio_s = 0;
};

struct MatchRule {
  double max_drift_ppm = 200;
  double tolerance_s = 0.005;
  bool one_take_per_capture = true;  // pulses and start/stop; an LTC run holds many takes
  int preferred_take = -1;           // breaks a tie: the take the file is named after, or −1
};

struct FileMatch {
  std::vector<int> chosen;  // per take: index into the candidates, or −1
  // Per take: when equally large consistent sets disagree about it, the candidate indices they
  // give it (−1 = none of them); chosen is then −1. Empty when the take is decided.
  std::vector<std::vector<int>> rivals;
};

// The largest set of candidates, at most one per take (and per capture when one_take_per_capture),
// in which any two members' audio-time difference equals their takes' start difference
// (`take_start_s`, tracker clock) within max_drift_ppm of it plus tolerance_s. Searched by
// growing a set from each candidate in turn, the takes nearest in time first, each checked
// against the anchor and against its nearest member; an anchor can only grow a set of the
// candidates whose offset (audio − tracker time) lies within the drift of the session's span of
// its own, so anchors are tried in decreasing order of that bound and the search stops once no
// remaining anchor can reach the best size. Cost O(K log K + anchors tried · takes · log K).
FileMatch MatchCaptures(const std::vector<double>& take_start_s, const std::vector<MatchCandidate>& candidates,
                        const MatchRule& rule, const JobControl& job = {});

}  // namespace facecap::prep
