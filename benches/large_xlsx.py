"""Write the million-point map (1000 speeds x 1000 loads of the thesis's loss model, as
examples/large_map.rs) as an xlsx workbook, sheet `map`, for `just bench-large-xlsx`.
Needs XlsxWriter (pip install XlsxWriter). Usage: python benches/large_xlsx.py OUT.xlsx
"""
import math
import sys

import xlsxwriter


def main(out):
    workbook = xlsxwriter.Workbook(out, {"constant_memory": True})
    sheet = workbook.add_worksheet("map")
    sheet.write_row(0, 0, ["speed [rpm]", "torque [Nm]", "efficiency [%]"])
    row = 1
    for i in range(1, 1001):
        n = 12.0 * i
        w = n * math.pi / 30.0
        t_max = min(80.874, 27273.0 / w)
        for load in range(1, 1001):
            t = t_max * load / 1000.0
            p = t * w
            sheet.write_row(row, 0, [n, round(t, 5), round(100.0 * p / (p + 300.0 + 0.35 * t * t + 1.5 * w), 4)])
            row += 1
    workbook.close()


if __name__ == "__main__":
    main(sys.argv[1])
