"""Writes the example notebooks (run: python examples/_make_notebooks.py); the tests execute them.

The notebooks choose no matplotlib backend, so that Jupyter shows their figures; the tests
run them with MPLBACKEND=Agg.
"""
import nbformat as nbf


def notebook(path, cells):
    nb = nbf.v4.new_notebook()
    nb.metadata["kernelspec"] = {"name": "python3", "display_name": "Python 3", "language": "python"}
    nb.cells = [nbf.v4.new_markdown_cell(c[1]) if c[0] == "md" else nbf.v4.new_code_cell(c[1])
                for c in cells]
    nbf.write(nb, path)

notebook("examples/01-spring-design-janssen.ipynb", [
 ("md", "# Spring design for a packed bed with Janssen's analysis\n\n"
        "A water-processing packed bed must stay compressed over its whole length. Its spring "
        "pushes from the top, the wall friction carries part of the load, so the axial stress "
        "decays with depth (eq 2.12). This notebook finds the smallest spring force that keeps "
        "sigma_z >= sigma_min everywhere, shows how wide the answer is over characteristic "
        "ranges of mu and K (EN 1991-4 style bounds), and inverts the design: how long a bed a "
        "given spring keeps compressed."),
 ("code", "import numpy as np\nimport matplotlib.pyplot as plt\n\n"
          "from granucol import janssen, load_case\n\n"
          "case = load_case('alumina-pmma').with_overrides({'column.length': '225 mm',\n"
          "                                                 'material.unit_weight': '0.69 g/cm^3'})\n"
          "column = janssen.column_from_case(case)\n"
          "print(f'K = {column.K:.4f}, mu = {column.mu}, R = {column.radius} mm')"),
 ("code", "design = column.spring_design(min_stress=0.010, length=case.column.length, safety_factor=1.5)\n"
          "print(f'required top stress {design.top_stress_required:.4f} MPa = {design.force_required:.1f} N')\n"
          "print(f'with safety factor 1.5: {design.force:.1f} N')\n"
          "z = np.linspace(0, case.column.length, 200)\n"
          "fig, ax = plt.subplots()\n"
          "ax.plot(column.sigma_z(z, design.top_stress_required), z, label='required spring')\n"
          "ax.plot(column.sigma_z(z, design.top_stress), z, label='with safety factor')\n"
          "ax.axvline(0.010, color='k', ls=':', label='sigma_min')\n"
          "ax.invert_yaxis(); ax.set_xlabel('sigma_z [MPa]'); ax.set_ylabel('depth [mm]'); ax.legend()\n"
          "assert np.min(column.sigma_z(z, design.top_stress_required)) >= 0.010 * (1 - 1e-9)"),
 ("md", "## Bounds over characteristic values\n\nThe design depends on mu K through "
        "exp(2 mu K L / R): a modest spread of the wall friction gives a wide spread of forces."),
 ("code", "b = janssen.mobilization_bounds(0.010, column.unit_weight, column.radius, case.column.length,\n"
          "                               mu_range=(0.30, 0.42), K_range=(0.40, 0.55))\n"
          "print(f'spring force between {b.min * column.area:.0f} N and {b.max * column.area:.0f} N')\n"
          "print('at', b.at_min, 'and', b.at_max)\n"
          "assert b.min * column.area < design.force_required < b.max * column.area"),
 ("md", "## The inverse: how much bed does a spring keep compressed?"),
 ("code", "for force in (100.0, 200.0, 400.0):\n"
          "    length = column.compressed_length(force / column.area, 0.010)\n"
          "    print(f'{force:5.0f} N spring keeps {length:6.1f} mm at >= 0.010 MPa')"),
])

notebook("examples/02-fourier-bessel-fields.ipynb", [
 ("md", "# The exact elastic column: Fourier-Bessel fields and the K(z) iteration\n\n"
        "Thesis chapter 3: Love's strain function with a Fourier-Bessel potential gives the "
        "exact stresses of an elastic column whose wall carries the Janssen shear. Its wall "
        "ratio tau/sigma_r (mu_close) shows how far Janssen's assumption is from Coulomb's law, "
        "and the K(z) iteration of Fig 3.13 closes the gap."),
 ("code", "import numpy as np\nimport matplotlib.pyplot as plt\n\n"
          "from granucol import fourier_bessel as fb, load_case\n\n"
          "problem = fb.from_case(load_case('alumina-pmma'))\n"
          "solution = fb.solve(problem)\n"
          "r = np.linspace(0, problem.radius, 41)\n"
          "z = np.linspace(0, problem.length, 151)\n"
          "fields = solution.fields(r, z)   # xarray Dataset, compression-positive\n"
          "fields"),
 ("code", "# equilibrium check: the section mean of sigma_z equals Janssen's sigma_z\n"
          "from granucol import janssen\n"
          "mean = solution.mean_sigma_z(z)\n"
          "ref = janssen.sigma_z(z, problem.surcharge, 0.0, problem.K, problem.mu, problem.radius)\n"
          "print('max |mean - Janssen| =', np.abs(mean - ref).max(), 'MPa')\n"
          "assert np.abs(mean - ref).max() < 1e-4"),
 ("code", "improvement = fb.improve(problem, iterations=2, z=z)\n"
          "fig, (a, b) = plt.subplots(1, 2, figsize=(10, 4))\n"
          "for it in improvement.iterations:\n"
          "    a.plot(z, it.K, label=f'iteration {it.index}')\n"
          "    b.plot(z, it.mu_close, label=f'iteration {it.index}')\n"
          "b.axhline(problem.mu, color='k', ls='--')\n"
          "a.set_xlabel('z [mm]'); a.set_ylabel('K(z)'); b.set_xlabel('z [mm]'); b.set_ylabel('mu_close')\n"
          "a.legend(); b.legend()\n"
          "for it in improvement.iterations:\n"
          "    print(it.index, {k: f'{100 * v:.2f} %' for k, v in it.error(problem.mu).items()})"),
])

notebook("examples/03-cap-triaxial.ipynb", [
 ("md", "# A Drucker-Prager cap at a material point: consolidation and a triaxial test\n\n"
        "The material update is a plain function on arrays of points (tension-positive, "
        "axisymmetric components rr, zz, tt, rz); the driver mixes stress and strain control."),
 ("code", "import numpy as np\n\n"
          "from granucol import constitutive, load_case\n"
          "from granucol.constitutive import driver\n"
          "from granucol.plots import constitutive as cplots\n\n"
          "material = constitutive.from_case(load_case('alumina-pmma'))   # the cap model\n"
          "hydro = driver.hydrostatic(material, pressure=0.1)\n"
          "print('volumetric strain at p = 0.1 MPa:', float(-hydro.eps_v.min()))  # Fig 5.8: 0.13-0.15"),
 ("code", "tri = driver.triaxial(material, pressure=0.05)\n"
          "fig = cplots.meridional(tri, material, 'triaxial after consolidation to 0.05 MPa')\n"
          "alpha = material.alpha\n"
          "print('final sqrt(J2) / cone:', float(tri.sqrtJ2[-1] / (-alpha * tri.I1[-1])))"),
 ("code", "# one vectorized update of many points, with the algorithmic tangent\n"
          "n = 5\n"
          "stress = np.zeros((n, 4)); state = material.initial_state(n)\n"
          "dstrain = np.tile([-1e-4, -5e-3, -1e-4, 0.0], (n, 1)) * np.linspace(0.2, 1, n)[:, None]\n"
          "new_stress, new_state, tangent, status = material.update(stress, state, dstrain)\n"
          "print(new_stress.round(6)); print(tangent.shape, status)"),
])

notebook("examples/04-fem-mobilization-uncertainty.ipynb", [
 ("md", "# The mobilization force by FEM, with uncertainty\n\n"
        "The FE mobilization test (Figs 6.16-6.17): a column on the frictional wall with a "
        "bottom support stress, pushed by a rigid platen until it slides as a rigid body. Here "
        "on a coarse elastic mesh so that it runs in seconds; the reference analysis is "
        "`granucol mobilize` (75 x 25, cap)."),
 ("code", ""
          "from granucol import load_case, mobilization, studies\n\n"
          "case = load_case('alumina-pmma-scatter').with_overrides(\n"
          "    {'material.model': 'elastic', 'mesh.nr': 8, 'mesh.nz': 16})\n"
          "fem = mobilization.fem_mobilization(case)\n"
          "jan = mobilization.janssen_mobilization(case)\n"
          "print(f\"FEM {fem.sigma_load:.5f} MPa, Janssen {jan['sigma_load']:.5f} MPa, \"\n"
          "      f\"force balance {fem.force_balance_error:.1e}, rigid ratio {fem.rigid_ratio:.4f}\")"),
 ("code", "samples = studies.montecarlo_samples(case, n=12, seed=1)\n"
          "result = studies.run_study('montecarlo', 'fem', case, samples, scheduler='inline')\n"
          "force = result.column('force')\n"
          "print(studies.summary(force))\n"
          "print('95 % spring force:', studies.quantile_with_ci(force, 0.95))"),
])
