"""A synthetic Epic-kitchens-tra-like data set, written in the ``irmt.dataset/1`` format.

Each sample draws one object of a Table I category in a simple kitchen scene, picks one of the
object's Table I motions, and derives from what the picture shows both the ground-truth
interaction region (the part to touch) and the trajectory J (31 × 3 [m], interaction frame,
J[0] = 0). The clip is the same scene with a "hand" blob (and forearm) moving along the image
projection of J from the region; the positive image is the scene without the hand; the negative
image is a scene of an object of another category.

Geometry and camera
-------------------
Objects are built in metres in the interaction frame (x from the robot towards the object, z
up, y = z × x: +y is the image's left) and drawn with a fixed oblique projection: a point
(x, y, z) lands at pixel ``(u0 + s (-y + 0.35 x), v0 + s (-z - 0.35 x))`` with
``s = H / span`` [px/m]; ``span`` (the metres the image height covers) is fixed per category,
so sizes in pixels map to sizes in metres once the category is known. Depth (x) shows as
receding faces drawn up and to the right at 0.35 × their length. The placement (u0, v0) is
random: the hand's whole path stays in view, the object may be cut by the border by up to 20 %
of its extent (a loose crop), so the region is seldom at the centre (center bias scores
AUC-J ≈ 0.72 on a 1000-sample test split, against 0.634 in the paper's Table II).
Trajectories and labels do not depend on the image size (the same seed gives the same
trajectories and labels at any resolution, and the same picture, rescaled, at any resolution
of the same aspect ratio).

What the image shows and what follows from it
---------------------------------------------
=================  =============================  =============================================
object             region (part drawn)            trajectory parameters read from the image
=================  =============================  =============================================
drawer             handle bar (any place on the   pull open: -x by 0.85 × drawer depth (the
                   drawer front)                  cabinet's receding side face); push close:
                                                  +x by how far the drawer stands out
cupboard, fridge,  door handle (near the free     revolute open/close: arc about the hinge
microwave          edge); hinges drawn on the     side (hinge marks: left = +y or right), radius
                   other edge                     = hinge-to-handle distance (door width);
                                                  close starts from the ajar angle drawn
microwave knob,    knob on the panel / front      turn-on / turn-off: quarter circle of the
hob knob           face                           knob's radius, clockwise / counterclockwise
                                                  as seen by the robot; adjust: +x by
                                                  0.01 + 0.6 × knob radius
tap                lever tip / top knob           lift open / press close: lever tip's arc about
                                                  the pivot, lever length and side drawn,
                                                  press starts from the raised angle drawn;
                                                  turn-on / turn / turn-off: quarter circle of
                                                  the knob radius, CW / CW / CCW from above
box                lid tab / front face           lift open / press close: arc of the lid's
                                                  front edge about its back hinge, radius = box
                                                  depth (top face), press starts from the lid
                                                  angle drawn; throw: hop into the bin drawn
container, bottle, lid / cap                      rotate open / close: arc of the cap radius,
jar                                               CCW / CW seen from above
bottle, jar, cup   body / handle                  shake: up-down strokes of 0.25 × height
plate, knife,      near rim / handle              take: -x to the table's front edge (drawn);
spoon                                             put: +x to the mat drawn behind
plate, knife, pan  plate face / handle / pan      wash: strokes along +y of 0.5 × radius (0.4 ×
                   inside                         blade length); dry: strokes along +x
pan, bowl, cup     inside                         mix: 2 clockwise circles of 0.5 × inner radius
bowl               inside                         scoop: -x by 1.1 × radius dipping 0.8 × depth
bottle, pan, bowl  body / handle / rim            empty / pour: lift and carry over the bin /
cup                                               vessel drawn on the left or right
bottle, pan, bowl, body / handle / rim            move / remove: to the mat drawn on the right
plate, carrot                                     (-y) by its distance
lid                knob / near rim                throw: hop into the bin; turn: CW quarter
                                                  circle of the lid radius
kettle             handle (left or right side)    turn: CW quarter circle about the body axis,
                                                  radius = handle's distance from the axis
carrot, sausage    cut mark / near end            cut: 3 strokes along +x, sinking the
                                                  thickness at the mark; peel: +x along 0.8 ×
                                                  the length drawn
=================  =============================  =============================================

A model that ignores the image can at best learn each motion's mean trajectory
(:func:`mean_trajectory_baseline`); hinge sides, lever sides, handle sides and target sides
flip directions, and sizes and distances scale lengths, so the mean is far from most samples.
A small smooth perturbation (``noise`` [m], default 2 mm) is added to every trajectory and is
not visible.

Speed (2-core CPU, measured): 1000 samples of 112 × 112 px with 16-frame clips are drawn and
written in 6-8 s on idle cores (19 s while other jobs shared them); drawing is about 4 ms a
sample, the rest is PNG encoding. 134 MB on disk.
"""

from __future__ import annotations

from predictor.synthetic.baseline import mean_trajectory_baseline, mean_trajectory_rms
from predictor.synthetic.objects import SPANS
from predictor.synthetic.samples import SyntheticSample, generate_sample, motion_objects
from predictor.synthetic.writer import (
    GENERATOR_VERSION,
    MAX_CLIP_BYTES,
    MAX_IMAGE_SIDE,
    MAX_NOISE,
    generate_dataset,
)

__all__ = [
    "GENERATOR_VERSION",
    "MAX_CLIP_BYTES",
    "MAX_IMAGE_SIDE",
    "MAX_NOISE",
    "SPANS",
    "SyntheticSample",
    "generate_dataset",
    "generate_sample",
    "mean_trajectory_baseline",
    "mean_trajectory_rms",
    "motion_objects",
]
