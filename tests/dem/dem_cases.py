from granucol.cases import load_case

#: a narrow tube and coarse grains: ~100-200 grains, seconds per test
SMALL = {"column.radius": "12 mm", "dem.diameter": "6 mm", "history.bottom": "free",
         "loading.direction": "up"}


def small_case(**overrides):
    values = dict(SMALL)
    values.update({k.replace("__", "."): v for k, v in overrides.items()})
    return load_case("alumina-pmma", values)

