"""Word lists of the rule interpreter: synonyms map to the scene's canonical words."""

from __future__ import annotations

COLOUR_SYNONYMS: dict[str, str] = {
    "red": "red", "crimson": "red", "scarlet": "red", "ruby": "red", "reddish": "red",
    "green": "green", "emerald": "green", "lime": "green", "greenish": "green",
    "blue": "blue", "navy": "blue", "azure": "blue", "cobalt": "blue", "bluish": "blue",
    "brown": "brown", "wooden": "brown", "tan": "brown",
    "grey": "grey", "gray": "grey", "silver": "grey",
    "yellow": "yellow", "orange": "orange", "purple": "purple", "violet": "purple",
    "black": "black", "white": "white", "pink": "pink",
}

KIND_SYNONYMS: dict[str, str] = {
    "cube": "cube", "cubes": "cube", "block": "cube", "blocks": "cube", "brick": "cube",
    "bricks": "cube", "cuboid": "cube", "cuboids": "cube",
    "box": "box", "boxes": "box", "container": "box", "containers": "box", "bin": "box",
    "bins": "box", "tray": "box", "trays": "box", "crate": "box", "crates": "box",
    "basket": "box", "baskets": "box",
}

#: Words that stand for "an object of any kind".
GENERIC = {"object", "objects", "thing", "things", "item", "items", "stuff", "one", "ones", "toy", "toys"}

#: Words that select every object when nothing more specific is said.
ALL_WORDS = {"all", "everything", "every", "anything", "any", "each"}

#: Words that start an exclusion clause ("everything except the red one").
EXCLUSION_MARKERS = (
    "except for", "except", "apart from", "other than", "but not", "excluding", "besides",
    "save for", "without", "not", "no", "but", "never", "avoid", "ignore", "ignoring",
)

#: Words that end an exclusion and start a new inclusion ("not red, only blue").
INCLUSION_MARKERS = ("only", "just", "instead")
