"""granucol: granular material confined in a tube.

Janssen's analysis, the exact Fourier-Bessel elastic solution, Drucker-Prager
and cap plasticity, axisymmetric FEM with Coulomb wall friction and the
mobilization force. Units inside: N, mm, MPa, s.
"""

from granucol.cases import Case, load_case

__version__ = "0.1.0"

__all__ = ["Case", "load_case", "__version__"]
