"""Interaction commands: free text mapped onto the Table I vocabulary (action, object, motion).

``Command.parse`` accepts the paper's phrasings and a few natural ones:

==============================  =====================================================
text                            command (motion, object; action)
==============================  =====================================================
"pull open drawer"              pull open drawer (open)
"revolute open cupboard"        revolute open cupboard (open)
"open the fridge"               revolute open fridge (open: the motion listing fridge)
"turn-on tap", "turn on tap"    turn-on tap (turn-on); "turn the tap on" too
"mix bowl", "stir the bowl"     mix bowl (mix)
"take cup"                      take cup (take; cup is outside take's Table I list:
                                accepted with a logged warning, as Table VII uses it)
==============================  =====================================================

Articles and "please" are ignored; plural objects ("drawers") are accepted. A word that is not
in the vocabulary raises :class:`~predictor.errors.UnknownWordError` listing the closest known
words; a command without an object, with two motions or objects, or an action whose motions all
skip the object raises :class:`~predictor.errors.AmbiguousCommandError`.
"""

from __future__ import annotations

import logging
import re
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

from predictor.errors import AmbiguousCommandError, PredictionError, UnknownWordError
from predictor.vocabulary import MotionSpec, Vocabulary, closest, default_vocabulary

__all__ = ["STOPWORDS", "SYNONYMS", "Command"]

logger = logging.getLogger(__name__)

STOPWORDS: frozenset[str] = frozenset(
    {"the", "a", "an", "this", "that", "these", "those", "please", "my", "your", "its", "it"}
)
"""Words dropped before matching."""

SYNONYMS: Mapping[str, str] = {
    "stir": "mix",
    "switch on": "turn-on",
    "switch off": "turn-off",
    "pick up": "take",
}
"""Phrases read as a motion of Table I (used only when that motion is in the vocabulary)."""

_PARTICLES = ("on", "off")
_MAX_PHRASE = 4


@dataclass(frozen=True)
class Command:
    """An interaction command: the action class, the object category and the motion.

    ``str(command)`` is the canonical text "motion object" ("pull open drawer", "turn-on tap").
    """

    action: str
    object: str
    motion: str

    def __post_init__(self) -> None:
        for label in ("action", "object", "motion"):
            value = getattr(self, label)
            if not isinstance(value, str) or not value.strip():
                raise PredictionError(
                    f"Command.{label} must be a non-empty string, got {value!r}; "
                    "use Command.parse('pull open drawer') to build one from text"
                )

    def __str__(self) -> str:
        return f"{self.motion} {self.object}"

    def to_json(self) -> dict[str, str]:
        """``{"action": ..., "object": ..., "motion": ...}``."""
        return {"action": self.action, "object": self.object, "motion": self.motion}

    @classmethod
    def from_json(cls, data: Mapping[str, Any]) -> Command:
        """The inverse of :meth:`to_json`."""
        if not isinstance(data, Mapping):
            raise PredictionError(f"a command must be a JSON object, got {data!r}")
        missing = [k for k in ("action", "object", "motion") if k not in data]
        if missing:
            raise PredictionError(
                f"command {dict(data)!r} lacks {missing}; it needs action, object and motion"
            )
        return cls(action=data["action"], object=data["object"], motion=data["motion"])

    @classmethod
    def parse(cls, text: str, vocabulary: Vocabulary | None = None) -> Command:
        """Map free text onto the vocabulary (default :func:`default_vocabulary`).

        Raises:
            UnknownWordError: a word outside the vocabulary (lists the closest known ones).
            AmbiguousCommandError: no object, two motions or objects, an action none of whose
                motions lists the object, or an action contradicting the motion.
        """
        if not isinstance(text, str):
            raise PredictionError(f"a command is text, got {text!r}")
        vocab = vocabulary if vocabulary is not None else default_vocabulary()
        return _parse(text, vocab)


def _phrases(vocab: Vocabulary) -> dict[tuple[str, ...], tuple[str, str]]:
    """Token tuple -> (kind, canonical value); kinds: motion, action, object."""
    table: dict[tuple[str, ...], tuple[str, str]] = {}

    def add(phrase: str, kind: str, value: str) -> None:
        for variant in {phrase, phrase.replace("-", " ")}:
            key = tuple(variant.split())
            if key not in table:  # earlier kinds win (motion before action before object)
                table[key] = (kind, value)

    for spec in vocab.motions:
        add(spec.name, "motion", spec.name)
    for phrase, motion in SYNONYMS.items():
        if motion in vocab:
            add(phrase, "motion", motion)
    for action in vocab.actions:
        add(action, "action", action)
    for obj in vocab.objects:
        add(obj, "object", obj)
        for plural in (obj + "s", obj + "es"):
            add(plural, "object", obj)
    return table


def _suggest(word: str, vocab: Vocabulary) -> list[str]:
    """Closest canonical names to ``word``; a word inside a phrase suggests the phrase."""
    names = [*vocab.motion_names, *vocab.actions, *vocab.objects]
    names += [p for p, m in SYNONYMS.items() if m in vocab]
    by_part: dict[str, str] = {}
    for name in names:
        for part in name.replace("-", " ").split():
            by_part.setdefault(part, name)
    candidates = list(dict.fromkeys([*names, *by_part]))
    out: list[str] = []
    for hit in closest(word, candidates, n=6):
        full = hit if hit in names else by_part[hit]
        if full not in out:
            out.append(full)
    return out[:3]


def _tokens(text: str) -> list[str]:
    """The command's words, lower case, without punctuation and stop words."""
    cleaned = re.sub(r"[^a-z0-9\- ]+", " ", text.lower())
    tokens = [t for t in cleaned.split() if t.strip("-") and t not in STOPWORDS]
    if not tokens:
        raise AmbiguousCommandError(
            f"command {text!r} is empty; say a motion and an object, e.g. 'pull open drawer'"
        )
    return tokens


def _phrases_in(tokens: list[str], text: str, vocab: Vocabulary) -> list[tuple[str, str]]:
    """(kind, name) of each phrase, longest first from the left; particles as ``"particle"``."""
    table = _phrases(vocab)
    found: list[tuple[str, str]] = []
    i = 0
    while i < len(tokens):
        for size in range(min(_MAX_PHRASE, len(tokens) - i), 0, -1):
            hit = table.get(tuple(tokens[i : i + size]))
            if hit is not None:
                found.append(hit)
                i += size
                break
        else:
            word = tokens[i]
            if word in _PARTICLES:
                found.append(("particle", word))
                i += 1
                continue
            raise UnknownWordError(word, _suggest(word, vocab), text=text)
    return found


def _with_particles(
    particles: list[str], motions: list[str], actions: list[str], text: str, vocab: Vocabulary
) -> tuple[list[str], list[str]]:
    """Motions and actions once "on" / "off" joined "turn": "turn the tap on" -> turn-on."""
    if len(particles) == 1 and (motions == ["turn"] or (not motions and actions == ["turn"])):
        target = f"turn-{particles[0]}"
        if target in vocab:
            return [target], [a for a in actions if a != "turn"]
        raise UnknownWordError(particles[0], [], text=text)
    raise UnknownWordError(
        particles[0],
        [m for m in vocab.motion_names if m.endswith(particles[0])],
        text=text,
        hint=" (on/off only follow 'turn' or 'switch')",
    )


def _no_object(motions: list[str], actions: list[str], text: str, vocab: Vocabulary) -> Exception:
    """The error for a command without an object, listing the objects that would fit."""
    if motions:
        listed = vocab.motion(motions[0]).objects
    elif actions:
        specs = vocab.motions_for_action(actions[0])
        listed = tuple(dict.fromkeys(o for spec in specs for o in spec.objects))
    else:
        listed = vocab.objects
    return AmbiguousCommandError(
        f"command {text!r} names no object; add one of {', '.join(listed)}"
    )


def _motion_spec(
    motions: list[str], actions: list[str], obj: str, text: str, vocab: Vocabulary
) -> MotionSpec:
    """The motion named, or the one motion of the action named that lists ``obj``."""
    if motions:
        spec = vocab.motion(motions[0])
        if actions and actions[0] != spec.action:
            raise AmbiguousCommandError(
                f"command {text!r}: action {actions[0]!r} contradicts motion {spec.name!r} "
                f"(whose action is {spec.action!r}); drop one of them"
            )
        return spec
    if actions:
        candidates = vocab.motions_for_action(actions[0])
        if len(candidates) == 1:
            return candidates[0]
        listing = [s for s in candidates if obj in s.objects]
        if len(listing) != 1:
            options = "; ".join(f"{s.name} ({', '.join(s.objects)})" for s in candidates)
            why = "none" if not listing else "several"
            raise AmbiguousCommandError(
                f"command {text!r}: {why} of the motions of action {actions[0]!r} list "
                f"{obj!r}; say the motion, one of: {options}"
            )
        return listing[0]
    raise AmbiguousCommandError(
        f"command {text!r} names no action or motion; start with one of "
        f"{', '.join(vocab.motion_names)}"
    )


def _parse(text: str, vocab: Vocabulary) -> Command:
    found = _phrases_in(_tokens(text), text, vocab)
    motions = list(dict.fromkeys(v for k, v in found if k == "motion"))
    actions = list(dict.fromkeys(v for k, v in found if k == "action"))
    objects = list(dict.fromkeys(v for k, v in found if k == "object"))
    particles = [v for k, v in found if k == "particle"]
    if particles:  # "turn the tap on" -> turn-on
        motions, actions = _with_particles(particles, motions, actions, text, vocab)
    if len(motions) > 1:
        raise AmbiguousCommandError(f"command {text!r} names several motions {motions}; keep one")
    if len(objects) > 1:
        raise AmbiguousCommandError(f"command {text!r} names several objects {objects}; keep one")
    if len(actions) > 1:
        raise AmbiguousCommandError(f"command {text!r} names several actions {actions}; keep one")
    if not objects:
        raise _no_object(motions, actions, text, vocab)
    obj = objects[0]
    spec = _motion_spec(motions, actions, obj, text, vocab)
    if obj not in spec.objects:
        logger.warning(
            "command %r: object %r is not listed for motion %r in the vocabulary (%s); "
            "accepting it",
            text,
            obj,
            spec.name,
            ", ".join(spec.objects),
        )
    return Command(action=spec.action, object=obj, motion=spec.name)
