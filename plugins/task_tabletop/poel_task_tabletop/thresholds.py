"""Every threshold of the success and purpose-label tests, in one place.

Success functions (goals.py) and purpose labels (labels.py) read these
numbers and nothing else, so a change here changes the whole project
consistently, across every simulator.
"""

from __future__ import annotations

#: Purpose label "proximity": end effector within this distance of the object (m).
PROXIMITY_RADIUS = 0.15
#: Purpose label "lifting": object at least this far above its initial height (m).
LIFT_HEIGHT = 0.05

#: Posture goals: every free joint within this many radians of the target.
POSTURE_TOLERANCE = 0.2
#: Reaching goals: end effector within this distance of the cube centre (m).
REACH_RADIUS = 0.10
#: Pushing goals: cube centre within this distance (xy-plane) of the target (m).
PUSH_RADIUS = 0.15
#: Pick-and-place goals: the cube centre lies inside the box's inner footprint
#: shrunk by this margin (m), and no higher than this above the box floor (m).
BOX_INSIDE_MARGIN = 0.0
BOX_INSIDE_MAX_HEIGHT = 0.10

#: Pushing goal targets must be at least this far from the cube's start, so a
#: goal is never already satisfied at the start of an episode (m).
PUSH_MIN_DISPLACEMENT = 0.20

#: A near-object episode start places the end effector within this distance
#: of the object (m); it must be inside the proximity radius.
NEAR_START_RADIUS = 0.10

#: Objects beyond the table edge by more than this (m), or below the table top
#: by more than this, are put back at their default pose.
OFF_TABLE_MARGIN = 0.02
OFF_TABLE_DROP = 0.10
