"""Writing a computed map's outputs into its folder; returns what was written where."""

from __future__ import annotations

import json
from pathlib import Path
from typing import TYPE_CHECKING

from . import geojson_out
from .netcdf_out import write_netcdf
from .summary import summary, summary_text

if TYPE_CHECKING:
    from .result import RiskMap

PICTURES = ('png', 'svg')


def write_outputs(result: RiskMap, folder: Path, picture: str | None = 'png',
                  uk_zone: bool = False) -> dict[str, str]:
    """Write NetCDF, GeoJSON, the picture and the summary into ``folder``."""
    folder = Path(folder)
    files = {'netcdf': folder / 'risk_map.nc', 'boundary': folder / 'boundary.geojson',
             'cells': folder / 'cells.geojson', 'ed318': folder / 'zone_ed318.geojson'}
    write_netcdf(result, files['netcdf'])
    for name, build in (('boundary', geojson_out.boundaries), ('cells', geojson_out.cells),
                        ('ed318', geojson_out.ed318_zone)):
        files[name].write_text(json.dumps(build(result), allow_nan=False), encoding='utf-8')
    if picture is not None:
        from .picture import draw
        files['picture'] = folder / f'risk_map.{picture}'
        draw(result, files['picture'], uk_zone)
    files['summary'] = folder / 'summary.json'
    files['summary_text'] = folder / 'summary.txt'
    result.files = {k: str(v) for k, v in files.items()}
    data = summary(result)
    files['summary'].write_text(json.dumps(data, indent=1, allow_nan=False), encoding='utf-8')
    files['summary_text'].write_text(summary_text(data) + '\n', encoding='utf-8')
    return result.files
