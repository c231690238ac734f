"""Sound numerics: outward-rounded intervals, Taylor models, their IR walker, Lohner's carry."""
