$schema: "https://json-schema.org/draft/2020-12/schema"
description: hydrotools default pipeline config (configs/pipeline.yaml)
type: object
additionalProperties: false
required: [results, cooling, sfr, sph]
properties:
  results:
    type: string
    description: folder that receives every output
  cooling:
    type: object
    additionalProperties: false
    required: [config, redshifts, uvb, plot_nH]
    properties:
      config:
        type: string
        description: cooling config file passed to every cooling command
      redshifts:
        type: array
        minItems: 1
        items: {type: number, minimum: 0}
      uvb:
        type: array
        minItems: 1
        items: {type: string}
        description: UV backgrounds (none, katz96, treecool or a TREECOOL path)
      plot_nH:
        type: array
        minItems: 1
        items: {type: number, exclusiveMinimum: 0}
        description: hydrogen densities [cm^-3] drawn in the cooling-curve plots
  sfr:
    type: object
    additionalProperties: false
    required: [config]
    properties:
      config:
        type: string
        description: SH03 config file passed to every sfr command
  sph:
    type: object
    additionalProperties: false
    required: [runs]
    properties:
      runs:
        type: object
        description: problem name (sod1d, gresho2d, sedov3d, ...) -> SPH run config
        additionalProperties: {type: string}
