# Segment prompts for the VLM instruction generator and verifiers (build-data, generator: vlm).
# Placeholders: {kind}, {segment_text}, {turns}, {check}, {n_segments} (refine). Images are attached in the order listed.
system: >-
  You write and check navigation instructions for a robot that moves through indoor scenes.
  Be concise, concrete and faithful to what the images show.
generate:
  travel: >-
    The images are consecutive first-person frames; the green line on the ground marks the path.
    Describe the movement along the path in one short imperative sentence (turns in order, what
    the agent walks through). Do not mention the green line.
  branching: >-
    The first images are first-person frames with the path marked in green on the ground; the last
    image is an eight-view compass (front, front-left, left, back-left, back, back-right, right,
    front-right) at the decision point. Several paths are visible. In one imperative sentence, say
    which entrance to take using cues that distinguish it from the others (direction, room type,
    landmarks). Do not mention the green line.
  arrival: >-
    The first images are first-person frames with the path marked in green; the last image is an
    eight-view compass at the final position. In one imperative sentence, say where to stop so that
    the stopping location is unambiguous (room, nearby landmarks).
refine: >-
  Combine these route segments, in order, into one fluent instruction. Remove repetition; keep
  every turn, choice and the stopping description. Answer with exactly {n_segments} lines, one
  rewritten sentence per segment in the same order, without numbering (each line is checked
  against its segment again). Segments:
  {segment_text}
revise: >-
  This instruction segment failed a check ({check}): "{segment_text}". Rewrite it so it is
  correct for the images, in one imperative sentence.
verify:
  motion: >-
    The images are clean first-person frames of a route segment (no overlays). Instruction segment:
    "{segment_text}". Do the movements and turn directions in the text match the frames, in order?
    Answer with JSON {{"pass": true|false, "reason": "..."}}.
  choice: >-
    The images are clean first-person frames and an eight-view compass at a decision point.
    Instruction segment: "{segment_text}". Does the text identify the entrance the agent actually
    takes among the visible alternatives? Answer with JSON {{"pass": true|false, "reason": "..."}}.
  stop: >-
    The images are clean first-person frames and an eight-view compass at the final position.
    Instruction segment: "{segment_text}". Does the text describe the area where the agent stops?
    Answer with JSON {{"pass": true|false, "reason": "..."}}.
