"""The paper's own numbers and statements, read from its text (Cai & Chen), per figure.

Each anchor quotes the sentence it is read from (the founding paper's text, section
"Numerical results"); the numbers are drawn on maglevsim's figures and listed beside ours in
the report. A statement without a number is an anchor with ``x`` and ``y`` of ``None``.
This module is data only.
"""

from __future__ import annotations

from dataclasses import dataclass

__all__ = ["Anchor", "ANCHORS"]


@dataclass(frozen=True)
class Anchor:
    """One of the paper's numbers or statements about a figure.

    Attributes
    ----------
    figure : str
        ``"fig3"`` .. ``"fig9"``.
    what : str
        The quantity, in a few words.
    quote : str
        The paper's words.
    x, y : float or None
        The point on our figure's axes (``None``: a statement without a number).
    claim : str
        Key of the :class:`maglevsim.paper.claims.Claim` that judges it.
    """

    figure: str
    what: str
    quote: str
    x: float | None = None
    y: float | None = None
    claim: str = ""


ANCHORS: tuple[Anchor, ...] = (
    Anchor("fig3", "uncoupled single-span peak of Y_g",
           "the peak of maximum displacement ratio is ~1.7 when v/v_c = 0.6 for an "
           "uncoupling model", 0.6, 1.7, "fig3-uncoupled-peak"),
    Anchor("fig3", "coupled single-span peak of Y_g",
           "for a coupling model the peak of maximum displacement declines to 1.5 when "
           "v/v_c = 0.4", 0.4, 1.5, "fig3-coupled-peak"),
    Anchor("fig3", "coupled vs uncoupled below v/v_c = 0.4",
           "When v/v_c is <0.4, the coupled and uncoupled modes remain in good agreement",
           claim="fig3-agree-low"),
    Anchor("fig3", "two-span vs single span below v/v_c = 0.5",
           "when v/v_c < 0.5, the maximum displacement ratios at both xi = 0.5 and xi = 1.5 "
           "are much smaller than those of the single-span guideway",
           claim="fig3-two-span-smaller-argued"),
    Anchor("fig5", "the largest deflection",
           "the one-magnet case ... causes the largest beam deflection",
           claim="fig5-one-magnet"),
    Anchor("fig5", "4 and 8 magnets above 50 m/s",
           "The responses of four magnets and eight magnets have almost the same order "
           "deflections when the traveling velocity is greater than 50 m/s", 50.0, None,
           "fig5-four-eight"),
    Anchor("fig6", "maximum deflection vs cars",
           "No matter how many cars are included in the vehicle, the maximum beam deflection "
           "remains the same", claim="fig6-max-same"),
    Anchor("fig6", "duration vs cars",
           "the duration of deflections increases as car number increases",
           claim="fig6-duration"),
    Anchor("fig7", "peak-to-peak vs cars",
           "the single-car vehicle has the largest peak-to-peak acceleration and ... the "
           "multicar-vehicle peak-to-peak acceleration decreases", claim="fig7-p2p"),
    Anchor("fig7", "its cause",
           "which indicates that intercar restraints affect vehicle motions",
           claim="fig7-cause"),
    Anchor("fig8", "UTACV", "Based on the parameters in Table 1, the PSDs satisfy the ride "
           "comfort criterion", claim="fig8-utacv"),
    Anchor("fig8", "fundamental line vs cars",
           "at the fundamental frequency, the PSDs of acceleration decrease as car number "
           "increases", claim="fig8-fundamental"),
    Anchor("fig8", "higher harmonics vs cars",
           "at higher harmonic frequencies, this tendency is less clear",
           claim="fig8-harmonics"),
    Anchor("fig9", "lines vs speed", "the harmonic frequencies vary with traveling speed",
           claim="fig9-lines"),
)
