import sys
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
 ("code", "import numpy as np\nimport matplotlib\nmatplotlib.use('Agg')\nimport matplotlib.pyplot as plt\n\n"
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
